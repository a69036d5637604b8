# CapsuleBot: the default robot of capsule.
#
# Source of each value, after its '#':
#   paper      the CapsuleBot paper (../shared/paper, RA-L 2024), section named;
#   estimate   not in the paper: how it was estimated follows;
#   tuned      chosen in capsule's simulator to meet the criteria in docs/control.md, "Controllers";
#   calibrated set so that the simulated paper operating points give the paper's table.
# Units are in the key names; frames are those of docs/dynamics.md, "Frames and conventions".
name: capsulebot

body:
  mass_kg: 1.8                  # paper II-B: "approximately 1.8 kg"
  # estimate: summed over components: two wheel assemblies (0.13 kg each) at y = +-0.15 m,
  # two servos (89 g, Table I) at y = +-0.09 m, the rest (1.36 kg, battery 0.48 kg
  # included) as a 0.20 x 0.12 x 0.20 m box between the wheels.
  inertia_kg_m2: [0.0142, 0.0107, 0.0142]
  # estimate: 0.5 rho Cd A v linearised at 1 m/s with Cd A = 0.16 m^2 (the 0.48 x 0.28 m
  # side of the capsule with Cd about 1.2).
  linear_drag_n_s_m: 0.1

geometry:
  rotor_spacing_m: 0.30         # paper II-B: "distance between the two rotors is about 30 cm"
  # estimate: the rotor hub sits on the wheel shaft (the tilt axis), and the centre of
  # mass lies above the shaft, so the wheel mode is a self-balancing inverted pendulum
  # (paper III-B) and H < 0. Holding a slope beta at rest needs a lean delta with
  # sin(delta) = M r sin(beta) / (M_b l); with the COM 6 cm above the shaft the paper's
  # 10-degree incline (IV-C) takes a 24-degree lean and the steepest slope is 25 degrees.
  # To be identified (capsule fit).
  rotor_height_m: -0.06
  com_offset_x_m: 0.0           # estimate: the design is symmetric (paper II-B)
  wheel_radius_m: 0.14          # paper II-B: wheel diameter about 28 cm
  track_m: 0.30                 # estimate: each wheel is centred on its rotor (paper II-A), so track = D
  size_m: [0.28, 0.48, 0.28]    # paper II-B: length = height = 28 cm, width about 48 cm

wheels:
  # estimate: wheel 37.3 g + motor 46.6 g + propeller 9 g (Table I) + slip ring, gear and
  # bearing (about 37 g) turn with the shaft in wheel mode.
  mass_kg: 0.13
  # estimate: the whole wheel-rotor assembly about its shaft, which is the wheel's axle on
  # the ground and the tilt axis in the air (docs/dynamics.md). The wheel (37.3 g, Table I):
  # two hollow carbon plates of radius 0.14 m, taken as 80 % of the mass in a rim between
  # r = 0.11 and 0.14 m (4.7e-4) and 20 % in spokes and columns as a disc (7e-5); the motor
  # (46.6 g) about a diameter through the shaft, a 35 x 20 mm cylinder 1 cm off it (1e-5);
  # the propeller (9 g) about a diameter of its disc, half its spin inertia (8e-6); slip
  # ring, gear and bearings (37 g) within 2 cm of the shaft (under 1.5e-5). Sum 5.7e-4;
  # the rim's share is the uncertain part.
  inertia_kg_m2: 0.0006
  rolling_resistance: 0.02      # estimate: narrow hard wheel rims on an indoor floor
  yaw_damping_n_m_s: 0.02       # estimate: tyre scrub of two narrow contact patches
  # Serway and Jewett, Physics for Scientists and Engineers, Table 5.1: rubber on dry
  # concrete, static 1.0 (kinetic 0.8). Rolling without slip needs the static value.
  friction_coefficient: 1.0

rotors:
  # estimate: the paper's noise test ran the rotors at 45-50 % throttle "to simulate the
  # actual aerial mode" (IV-B); hover thrust 8.83 N per rotor at u = 0.475 with the
  # curve below gives F_max = 27 N (2.8 kgf), in line with a 1500 KV F90 on 6S with
  # 7-inch three-blade propellers.
  max_thrust_n: 27.0
  min_thrust_n: 0.5             # estimate: idle spin of an armed ESC
  thrust_curve_quadratic: 0.6   # estimate: typical PX4 THR_MDL_FAC for 5-7 inch propellers
  thrust_voltage_exponent: 2.0  # estimate: thrust ~ rpm^2 ~ voltage^2 at fixed command
  time_constant_s: 0.03         # estimate: spin-up of a 7-inch propeller on a 2806 motor
  drag_torque_coeff_m: 0.015    # estimate: torque/thrust ratio of 7-inch propellers
  rotor_drag_n_s_m: 0.0         # not modelled until a fit gives it (capsule fit --rotor-drag)
  rotor_drag_moment_n_s: 0.0    # not modelled until a fit gives it
  diameter_m: 0.1778            # paper II-A: HQ 7x4x3, 7-inch propeller
  # estimate: the HQ 7x4x3 (9 g) as three tapered blades from hub to tip at 0.089 m
  # (0.6 m L^2 / 3: 1.4e-5) plus the F90's bell (about 15 g of magnets and can at 15 mm:
  # 3.4e-6). With the speed below, 2.8e-2 N m s of angular momentum per rotor at hover.
  spin_inertia_kg_m2: 1.8e-5
  # estimate: the F90 1500 KV on 22.8 V turns 3580 rad/s unloaded; a 7-inch three-blade
  # propeller at full throttle holds it near 75 % of that. At 27 N this gives a thrust
  # coefficient F / (rho n^2 D^4) = 0.12, typical of 7x4 three-blade propellers.
  max_speed_rad_s: 2700.0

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
  full_voltage_v: 25.2          # paper Table I: 6S LiPo, 4.2 V a cell
  empty_voltage_v: 21.0         # 3.5 V a cell
  nominal_voltage_v: 22.8       # 3.8 V a cell; the thrust curve's reference
  capacity_ah: 3.0              # paper Table I: 3000 mAh
  internal_resistance_ohm: 0.025  # estimate: 75C 6S pack
  # estimate: the common LiPo practice of landing with 20 % of the capacity left (below
  # about 3.7 V a cell at rest the voltage falls steeply and the cells age).
  reserve_fraction: 0.2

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
    spinup_s: 0.03                         # tuned (docs/control.md, "Take-off ramp"): thrust ramp to 130 % of the weight; 0.25 s lets the wheel balance loop run away (the incline_cliff take-off falls over), the rotors lag 0.03 s anyway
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
  # Rolling: energy per metre P(v) / v = P_idle / v + C_rr M g / eta_gear + (copper) / v
  # falls with the speed (idle is 4.89 of the 5.2 W), so the energy-optimal rolling speed
  # is the fastest the balance loop allows: the wheel NLP's speed limit (ocp), a margin
  # under servos.speed_limit_rad_s x r = 0.98 m/s. The power is the wheel model's on level
  # ground at that speed (docs/planner.md, "Rolling"); the paper's 5.2 W at 0.5 m/s (IV-A)
  # calibrates power.avionics_w.
  wheel_power_w: 5.25           # derived: 4.89 W idle + 0.353 W rolling resistance + 0.005 W copper
  wheel_speed_mps: 0.6          # the rolling speed limit (ocp::SettingsFromRobot)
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

airframe:                       # the rotor layout capsule fit identifies (docs/sysid.md)
  model: bicopter               # the two tilting rotors of geometry; multirotor: the rotors listed
  motor_outputs: [0, 1]         # rotor i's command: the log's output k (motor{k+1}_cmd of the flight-log CSV)
  command_unit: normalised      # the onboard controller logs u in [0, 1] (pwm_us: PWM pulse widths)
  command_range: [0, 1]         # the command at zero and at full thrust
  rotors: []                    # multirotor only: {position_m, axis, spin, tilt_axis, servo} each
