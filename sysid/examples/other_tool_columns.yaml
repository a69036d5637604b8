# Column mapping (docs/sysid.md, "Another tool's CSV"): how a CSV written by another
# identification tool reads as capsule's flight-log CSV, unchanged:
#   capsule fit --log flight.csv --columns sysid/examples/other_tool_columns.yaml --robot R.yaml --out fitted.yaml
# Its CSV: one row per IMU sample, `timestamp` in microseconds since boot, the gyro in
# deg/s and the accelerometer in m/s^2 in the body's FRD axes, the attitude as the NED/FRD
# quaternion q0..q3 (q0 the scalar), the NED velocity, the four rotors' PWM pulse widths
# u0..u3 (us) and the battery voltage; no flight mode (the in-air detection votes without
# it). The robot file's airframe then says command_unit pwm_us, the PWM range, and
# motor_outputs 0..3 (the index into the motor columns below).
time: {column: timestamp, unit: us}
gyro: {columns: [gx, gy, gz], unit: deg/s, frame: FRD}
accel: {columns: [ax, ay, az], unit: m/s^2, frame: FRD}
attitude: {columns: [q0, q1, q2, q3], frame: NED/FRD}
velocity: {columns: [vn, ve, vd], unit: m/s, frame: NED}
motors: {columns: [u0, u1, u2, u3], unit: us}
battery_v: {column: vbat, unit: V}
