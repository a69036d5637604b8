# A DJI F450 quadrotor flown by PX4, the airframe of ../shared/data/logs/px4_f450_hops.ulg,
# for `capsule fit` with the generic multirotor model (docs/sysid.md). Its own values
# (body, geometry, rotors, battery, airframe) say their source after '#'; the sections
# copied from robot/capsulebot.yaml (servos, power, control, planning, maps, sim, bridge)
# are CapsuleBot's: the file must hold every key, and the fit does not read them.
name: quad_f450

body:
  # estimate: DJI F450 frame 282 g, four 2212 motors with ESCs and 9.4 in propellers
  # (about 100 g a corner), a 4S battery (BAT_N_CELLS = 4 in the log) of about 350 g,
  # flight controller, GPS and wiring: about 1.5 kg. Given, not fitted: the fitted thrust
  # scales with it.
  mass_kg: 1.5
  # estimate: the four corners as 0.1 kg points at 0.225 m from the centre (x = y =
  # 0.159 m), the remaining 1.1 kg as a 0.15 x 0.15 x 0.08 m box at the centre.
  inertia_kg_m2: [0.0125, 0.0125, 0.0239]
  linear_drag_n_s_m: 0.1        # estimate: like CapsuleBot's (0.5 rho Cd A at 1 m/s)

geometry:
  # The quadrotor's rotors are listed under airframe; these keys only describe the
  # frame to the rest of capsule (the bi-copter's commands do not apply to it).
  rotor_spacing_m: 0.318        # F450: motor-to-motor along a side, 0.450 m / sqrt(2)
  rotor_height_m: 0.03          # estimate: motor tops 3 cm above the COM (battery below the plate)
  com_offset_x_m: 0.0           # estimate: the frame is symmetric
  # placeholders: a quadrotor has no wheels; the robot file's checks need a wheel that
  # holds the propeller, so these are sized to the propeller.
  wheel_radius_m: 0.13
  track_m: 0.318
  size_m: [0.45, 0.45, 0.30]    # F450 motor-to-motor diagonal 450 mm; height with landing gear

wheels:                         # placeholders: a quadrotor has no wheels
  mass_kg: 0.001
  inertia_kg_m2: 0.000001
  rolling_resistance: 0.02
  yaw_damping_n_m_s: 0.02
  friction_coefficient: 1.0

rotors:
  # estimate: 2212 920 KV motors with 9.4 in propellers on 4S give about 900 g (8.8 N)
  # each at full throttle; hover at 1.5 kg is then 42 % of it.
  max_thrust_n: 8.8
  min_thrust_n: 0.3             # estimate: idle spin of an armed ESC (PWM_MAIN_MIN 1230 us in the log)
  thrust_curve_quadratic: 0.6   # estimate: typical PX4 THR_MDL_FAC for 9-10 inch propellers
  thrust_voltage_exponent: 0.0  # the log's voltage is not used for the thrust (0 ignores it)
  time_constant_s: 0.05         # estimate: spin-up of a 9.4 in propeller on a 2212 motor
  drag_torque_coeff_m: 0.016    # estimate: torque/thrust ratio of 9-10 inch propellers
  rotor_drag_n_s_m: 0.0         # not modelled until a fit gives it (capsule fit --rotor-drag)
  rotor_drag_moment_n_s: 0.0    # not modelled until a fit gives it
  diameter_m: 0.239             # DJI 9450 propeller, 9.4 in
  # estimate: a 13 g 9.4 in propeller as two tapered blades to 0.12 m (0.6 m L^2 / 3)
  # plus a 2212 motor's bell; the fit does not read it.
  spin_inertia_kg_m2: 4.0e-5
  # estimate: 920 KV on 14.8 V turns 1430 rad/s unloaded, about 80 % of it at full throttle.
  max_speed_rad_s: 1140.0

servos:
  # paper II-A: Feetech STS3025BL, 1:1 gear to the shaft.
  tilt_limit_deg: 40.0          # estimate: a control limit; the shaft itself turns freely
  rate_limit_deg_s: 400.0       # estimate: STS3025 no-load speed (about 7 rad/s)
  time_constant_s: 0.02         # estimate: STS3025 position loop
  torque_limit_n_m: 2.9         # estimate: STS3025 stall torque, 30 kg cm at 12 V
  speed_limit_rad_s: 7.0        # estimate: STS3025 no-load speed
  velocity_gain_n_m_s: 1.0      # estimate: stiffness of the servo's speed loop

power:
  air_density_kg_m3: 1.225      # ISA sea level
  # calibrated: with motor_esc_efficiency 0.80, the simulated 0.5 m/s flight draws the
  # paper's 480.6 W (IV-A); the propeller spins inside its wheel, hence the low value.
  figure_of_merit: 0.5589
  motor_esc_efficiency: 0.80    # estimate: a 45 A ESC and F90 motor at partial load
  # calibrated: the rest of the paper's 5.2 W rolling at 0.5 m/s on a 1 m circle (IV-A).
  avionics_w: 3.69
  servo_idle_w: 0.6             # estimate: STS3025 electronics, powered in both modes
  servo_torque_constant_n_m_per_a: 1.0  # estimate: 2.9 N m stall at about 2.9 A
  servo_resistance_ohm: 4.0     # estimate: 12 V / 2.9 A stall
  servo_gear_efficiency: 0.6    # estimate: small spur gearbox plus the 1:1 transfer gear

battery:
  full_voltage_v: 16.2          # the log's BAT_V_CHARGED 4.05 V x 4 cells
  empty_voltage_v: 14.0         # the log's BAT_V_EMPTY 3.5 V x 4 cells
  nominal_voltage_v: 14.8       # 4S nominal
  capacity_ah: 3.3              # estimate: a common F450 battery
  internal_resistance_ohm: 0.02 # estimate
  reserve_fraction: 0.2         # estimate: land with 20 % of the capacity left

control:
  aerial:
    position_p_1_s: [1.0, 1.0, 1.5]       # tuned
    velocity_p_1_s: [3.0, 3.0, 4.0]       # tuned
    velocity_i_1_s2: [0.5, 0.5, 2.0]      # tuned
    max_tilt_deg: 30.0                    # tuned
    max_accel_mps2: 4.0                   # tuned
    attitude_p_1_s: [8.0, 8.0, 4.0]       # tuned, paper III-A attitude P loop
    rate_p: [0.30, 0.22, 0.20]            # tuned, paper III-A rate PID
    rate_i: [0.40, 0.30, 0.20]            # tuned
    rate_d: [0.004, 0.003, 0.0]           # tuned
    rate_integral_limit_n_m: [0.2, 0.2, 0.2]  # tuned
    max_rate_rad_s: 6.0                   # tuned
  terrestrial:
    # The balance cascade's closed-loop poles; its K_p, K_d, K_v and K_vi are placed on the
    # wheel model at sim.control_rate_hz (docs/control.md, "Wheel balance gains").
    # tuned: the poles of the cascade tuned for COM 6 cm (K_p 38, K_d 5.7, K_v 2.2, K_vi 2.1)
    balance_natural_frequency_rad_s: 72.80
    balance_damping: 0.2177
    balance_decay_rates_1_s: [6.180, 1.267]
    max_pitch_ref_deg: 35.0               # tuned
    pitch_i: 2.8                          # tuned, K_i^terr
    yaw_rate_gain: 2.0                    # tuned, K_gamma^terr
  transition:
    # paper III-B: an outer wheel-position loop around the balance cascade; the loop's
    # form is capsule's (docs/control.md, "Controllers").
    position_p_1_s: 2.5                   # tuned
    position_i_1_s2: 4.8                  # tuned
    max_speed_mps: 0.32                   # tuned
    max_accel_mps2: 1.1                   # tuned
    differential_p_1_s: 5.0               # tuned
    done_tolerance_deg: 2.0               # issue criterion: rotors within 2 degrees of vertical
    done_hold_s: 0.2
  mode:
    spinup_s: 0.25                         # tuned: thrust ramp to 130 % of the weight
    landing_descent_mps: 0.4
    max_touchdown_speed_mps: 1.0
  estimator:
    # control/estimator.h: a complementary filter for the attitude, a Kalman filter on the
    # motion capture for position and velocity.
    accel_gain_1_s: 0.5                   # tuned
    gyro_bias_gain_1_s2: 0.02             # tuned
    heading_gain: 0.05                    # tuned: a 0.2 s time constant at 100 Hz
    heading_bias_gain_rad_s: 0.002        # tuned
    jerk_noise_m2_s5: 10.0                # tuned

planning:
  wheel_power_w: 5.2            # paper IV-A, Table "Power/Efficiency"
  wheel_speed_mps: 0.5          # paper IV-A
  wheel_climb_efficiency: 0.5   # estimate
  # Flight is priced from the rotor and power models at this file's mass, drag and figure
  # of merit (dynamics/flight_power.h; `capsule robot show` prints the derived figures).
  air_power_factor: 1.0         # calibration of the flight power model (1: the model as it is)
  max_air_speed_mps: 2.0        # estimate: the cruise speed limit of mapped indoor and near-ground flight
  max_climb_mps: 1.5            # estimate: the onboard position loop's climb rate
  takeoff_climb_mps: 0.5        # estimate: the onboard's lift-off transient
  takeoff_align_s: 2.0          # estimate: the paper's transitional state (III-B)
  takeoff_spinup_s: 1.0         # estimate
  time_weight_j_per_s: 0.0
  air_noise_db_at_1m: 85.4      # paper IV-B
  wheel_noise_db_at_1m: 53.1    # paper IV-B

maps:
  unknown_space_roll: head_room # unobserved space above observed free space is head room, never ground
  unknown_space_fly: obstacle   # the robot never flies through unobserved space
  max_slope_deg: 12.0           # paper IV-C climbed about 10 degrees
  max_step_m: 0.03              # paper IV-C rolled over 2-3 cm blocks
  clearance_margin_m: 0.05
  floor: auto                   # a floor under observed free space that has none: auto, none or a height [m]
  sensor_blind_band_m: 0.2      # the band above the floor the mapping sensor never saw (a lidar 0.2 m up)
  max_hole_m: 0.5               # unknown pockets inside observed free space up to this size count as free
  inflate_m: 0.0                # point maps: radius that grows each occupied voxel into a surface
  transform_scale: 1.0          # the map's frame: p_W = s R(roll, pitch, yaw) p_map + t
  transform_rpy_deg: [0.0, 0.0, 0.0]
  transform_translation_m: [0.0, 0.0, 0.0]

sim:
  control_rate_hz: 400.0        # paper II-B: attitude estimate at 400 Hz
  substeps: 1                   # RK4 steps per control period
  gyro_noise_rad_s: 0.0         # off by default; ICM20608: about 0.002 rad/s at 400 Hz
  accel_noise_mps2: 0.0         # off by default; ICM20608: about 0.014 m/s^2 at 400 Hz
  gyro_bias_rad_s: 0.0
  accel_bias_mps2: 0.0
  sensor_delay_s: 0.0
  estimator_in_loop: 1          # the controllers see control/estimator.h's estimate, not the truth
  # estimate: a room-scale optical motion capture streamed to the robot over a radio link:
  # Qualisys measured 6-7 ms from exposure to the host at 200 Hz (ETH Zurich's test,
  # qualisys.com); with the link, 10 ms and 100 Hz. Noise: OptiTrack PrimeX 22 cameras
  # 1 m away hold +-0.12 to +-0.74 mm (Fraunhofer IPK, arXiv 2502.21189); 0.5 mm and
  # 0.2 degrees of heading for cameras 3-5 m away.
  mocap_rate_hz: 100.0
  mocap_noise_m: 0.0005
  mocap_yaw_noise_rad: 0.0035
  mocap_delay_s: 0.01

bridge:                         # the MAVLink link (docs/firmware_bridge.md)
  max_air_speed_mps: 3.0        # estimate: 1.5 x planning.max_air_speed_mps
  max_setpoint_jump_m: 0.5      # estimate: 10x a 1 m/s step at 20 Hz
  link_timeout_s: 3.0           # estimate: 3 missed 1 Hz heartbeats are link loss
  prestream_s: 1.0              # PX4 offboard needs setpoints before the switch
  setpoint_timeout_s: 1.0       # PX4 COM_OF_LOSS_T default
  heartbeat_rate_hz: 1.0        # MAVLink heartbeat convention
  telemetry_rate_hz: 50.0       # estimate: ATTITUDE / LOCAL_POSITION_NED for tracking
  heartbeat_wait_s: 10.0        # estimate
  command_timeout_s: 0.5        # estimate: well above a loopback or 57600-baud round trip
  mission_timeout_s: 0.25       # estimate: QGroundControl-like mission retry timer

airframe:
  # PX4 quad_x (SYS_AUTOSTART 4011, DJI F450; MOT_ORDERING 0): motor 1 front right and 2
  # rear left turn counter-clockwise seen from above, 3 front left and 4 rear right
  # clockwise. PX4 gives the positions in FRD; here they are FLU (y to the left), the
  # F450's 0.225 m arms at 45 degrees. Rotor i is the log's actuator_outputs.output[i];
  # the log's PWM_MAIN_MIN 1230 us is the armed idle (taken as zero thrust) and
  # PWM_MAIN_MAX 1950 us full thrust.
  model: multirotor
  motor_outputs: [0, 1, 2, 3]
  command_unit: pwm_us
  command_range: [1230, 1950]
  rotors:
    - {position_m: [0.159, -0.159, 0], axis: [0, 0, 1], spin: 1}
    - {position_m: [-0.159, 0.159, 0], axis: [0, 0, 1], spin: 1}
    - {position_m: [0.159, 0.159, 0], axis: [0, 0, 1], spin: -1}
    - {position_m: [-0.159, -0.159, 0], axis: [0, 0, 1], spin: -1}
