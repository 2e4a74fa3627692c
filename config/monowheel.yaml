# Monowheel vehicle parameters (ROS 2 parameter file).
# Generated from monowheel_sim/model/params.py by
#   python -m monowheel_sim.tools.generate
# Edit a copy for another vehicle; units are SI, angles in radians. Sections apply by
# the node's fully qualified name: the node options to sim_node in any namespace; the
# vehicle to every node given this file (sim_node, controller_node), in any namespace.
# rcl merges matching sections in file order and adds -p overrides to the /** section:
# keep /** last, so that a -p override wins over the section above it.
/**/sim_node:
  ros__parameters:
    # The world's options (monowheel_sim/config/world.py); "read-only" ones
    # can only be set at start-up.
    physics_rate_hz:    1000.0               # [Hz] physics steps per second of sim time, for every vehicle (dt = 1/rate, at most 0.01 s: the RK4 step that stays within 5e-7 rad of a converged run) (in [100, 100000], read-only)
    real_time_factor:   1.0                  # [1] sim seconds per wall second; 0 = as fast as possible (in [0, 1000])
    clock_rate_hz:      100.0                # [Hz] /clock messages per second of sim time; rounded to whole physics steps (in (0, 100000])
    publish_clock:      true                 # [-] publish /clock (the world owns sim time; other nodes use use_sim_time) (true or false, read-only)
    lockstep:           false                # [-] advance one publish period at a time, each once every publisher of cmd_torque, cmd_brake and cmd_couples has answered the state that began it (or ~/step is called): the closed loop is deterministic at any real_time_factor (true or false, read-only)
    lockstep_timeout_s: 1.0                  # [s] wall time a lockstep period waits for every controller; then the world runs free (with a warning) until every controller answers a period again (in (0, 3600])
    start_paused:       false                # [-] start paused at step 0 (~/pause false starts it), so that a recorder or a controller can connect before sim time moves (true or false, read-only)
    compiled_physics:   false                # [-] step every vehicle with the numba-compiled step (CompiledVehicle): bit for bit the same states, at a fraction of the CPU; it compiles, or loads its cache, at start-up (bench/RESULTS.md) (true or false, read-only)
    # vehicles: ['/mw2=vehicle_b.yaml']  # [-] more vehicles in this world, each NAMESPACE=FILE (a vehicle file read as NAMESPACE/sim_node reads it); stepped with this node's own vehicle, at its physics rate; set at run time to add (spawn) or remove (kill) vehicles (list of non-empty strings; default: none)
    # The vehicle's own options (monowheel_sim/config/vehicle.py).
    variant:            "full"               # [-] model variant: full (the complete model), paper (the Lagrangian of the paper's energies, eqs. 14 and 17) or printed (eqs. 20 and 21 as printed, errors included) (full or paper or printed, read-only)
    publish_rate_hz:    100.0                # [Hz] state topics per second of sim time (joint_states, powertrain_states, odom, wheel_pose, contact_wrench, tyre_contact); rounded to whole physics steps (in (0, 100000])
    cmd_timeout:        0.5                  # [s] sim time without a command after which that command goes to 0; 0 disables (in [0, 3600])
    publish_markers:    true                 # [-] publish the markers topic (RViz) (true or false)
    marker_rate_hz:     10.0                 # [Hz] markers per second of sim time; rounded to whole physics steps (in (0, 100000])
    publish_tf:         true                 # [-] broadcast the odom -> base_link transform on /tf, stamped like odom (needs tf2_msgs: without it, as on the PyPI install path, /tf is off and the node says so at start-up) (true or false, read-only)
    odom_frame_id:      "odom"               # [-] fixed frame of odom, wheel_pose and markers (REP 105) (non-empty)
    base_frame_id:      "base_link"          # [-] child frame of odom: the wheel centre, x forward, z up, not rotating (non-empty)
    contact_frame_id:   "wheel_contact"      # [-] frame of contact_wrench: the contact point, axes parallel to odom (non-empty)
    initial_theta1:     0.0                  # [rad] frame angle theta1 after start-up and after ~/reset (read at each reset) (in [-1e+06, 1e+06])
    initial_theta2:     0.0                  # [rad] wheel angle theta2 after start-up and after ~/reset (read at each reset) (in [-1e+06, 1e+06])
    initial_theta1_dot: 0.0                  # [rad/s] frame rate theta1_dot; also |rate| <= 0.1 rad * physics_rate_hz (the first step resolves it) after start-up and after ~/reset (read at each reset) (in [-10000, 10000])
    initial_theta2_dot: 0.0                  # [rad/s] wheel rate theta2_dot; also |rate| <= 0.1 rad * physics_rate_hz (the first step resolves it) after start-up and after ~/reset (read at each reset) (in [-10000, 10000])
/**:
  ros__parameters:
    wheel_radius:                 0.75                 # [m] R: rolling radius of the tyre (wheel centre height) (published)
    wheel_mass:                   35.0                 # [kg] M2: mass of the outer wheel: rim, tyre, rim gear (published)
    wheel_inertia:                17.7                 # [kg m^2] J2: moment of inertia of the outer wheel about its axle (estimate)
    body_mass:                    130.0                # [kg] M1: mass of everything on the inner frame: frame, engine, 80 kg rider (published)
    body_cog_distance:            0.3                  # [m] rho1: distance |O G1| from the wheel centre to the inner body CoG (estimate)
    body_cog_angle:               1.5707963267948966   # [rad] alpha: angle of O G1 in the frame axes; pi/2 puts G1 below O at theta1 = 0 (estimate)
    body_inertia:                 12.0                 # [kg m^2] J1: moment of inertia of the inner body about its CoG G1 (estimate)
    rim_drive_radius:             0.7                  # [m] Ri: pitch radius of the internal gear on the rim (estimate)
    pinion_radius:                0.05                 # [m] r: pitch radius of the driving pinion (must be < Ri) (estimate)
    gear_ratio:                   5.0                  # [1] ie3: reduction from engine shaft to pinion (engine turns ie3 times faster) (estimate)
    pinion_inertia:               0.002                # [kg m^2] J3: moment of inertia of the pinion about its axis (0 = massless) (estimate)
    engine_inertia:               0.003                # [kg m^2] Je: moment of inertia of the engine rotor and clutch (0 = massless) (estimate)
    drivetrain_efficiency:        0.95                 # [1] eta: drivetrain efficiency, engine shaft to rim: the wheel gets eta * ne * Ce in drive, the engine eta times the power it absorbs in overrun; 1 = lossless (estimate)
    rolling_resistance_length:    0.009                # [m] s: rolling resistance arm: couple Crr = s * Fy opposing the rolling (estimate)
    air_drag_coefficient:         0.35                 # [kg/m] k*S: air drag F = k*S*v^2 (k aerodynamic coefficient, S frontal area) (estimate)
    drag_height:                  0.0                  # [m] h: height above the road at which air drag acts on the frame and rider; 0 = at the wheel centre (the vehicle's own wheel_radius) (estimate)
    bearing_damping:              0.5                  # [N m s/rad] c: viscous damping of the frame-to-wheel rollers (estimate)
    friction_coefficient:         0.9                  # [1] mu_s: static tyre-road friction coefficient: the tyre rolls without slip while |Fx| <= mu_s * Fy (dry asphalt, peak: Wong, Theory of Ground Vehicles, table 1.3) (published)
    kinetic_friction_coefficient: 0.75                 # [1] mu_k: kinetic (sliding) tyre-road friction coefficient, 0 < mu_k <= mu_s: a sliding tyre gets Fx = -mu_k * Fy * sign(slip_speed) (dry asphalt, sliding: Wong, table 1.3) (published)
    road_grade:                   0.0                  # [rad] gamma: grade of the road under the vehicle, positive when it rises forward (+x); x is measured along the road, theta1 from its normal (standard)
    gravity:                      9.81                 # [m/s^2] g: gravitational acceleration (standard)
    max_engine_torque:            10.0                 # [N m] Ce_max: largest drive couple magnitude of the engine (estimate)
    max_engine_power:             6000.0               # [W] Pe_max: largest drive power of the engine, Ce * omega_engine (published)
    max_engine_speed:             942.4777960769379    # [rad/s] we_max: rev limiter: no drive couple beyond this engine speed (relative to the frame); 9000 rpm, a small motorcycle traction motor; 1e9 = no limit (published)
    max_engine_braking_torque:    10.0                 # [N m] Cr_max: largest engine-braking (regeneration) couple magnitude, Ce * omega_engine < 0 (estimate)
    max_engine_braking_power:     6000.0               # [W] Pr_max: largest engine-braking (regeneration) power magnitude (estimate)
    engine_curve_speed_1:         0.0                  # [rad/s] we_1: torque-speed table, point 1: engine speed (estimate)
    engine_curve_fraction_1:      1.0                  # [1] f_1: torque-speed table, point 1: largest drive couple / max_engine_torque (estimate)
    engine_curve_speed_2:         235.61944901923448   # [rad/s] we_2: torque-speed table, point 2: engine speed (estimate)
    engine_curve_fraction_2:      1.0                  # [1] f_2: torque-speed table, point 2: largest drive couple / max_engine_torque (estimate)
    engine_curve_speed_3:         471.23889803846896   # [rad/s] we_3: torque-speed table, point 3: engine speed (estimate)
    engine_curve_fraction_3:      1.0                  # [1] f_3: torque-speed table, point 3: largest drive couple / max_engine_torque (estimate)
    engine_curve_speed_4:         706.8583470577034    # [rad/s] we_4: torque-speed table, point 4: engine speed (estimate)
    engine_curve_fraction_4:      1.0                  # [1] f_4: torque-speed table, point 4: largest drive couple / max_engine_torque (estimate)
    engine_curve_speed_5:         942.4777960769379    # [rad/s] we_5: torque-speed table, point 5: engine speed (estimate)
    engine_curve_fraction_5:      1.0                  # [1] f_5: torque-speed table, point 5: largest drive couple / max_engine_torque (estimate)
    max_brake_torque:             600.0                # [N m] Cb_max: largest brake couple of the frame on the wheel (estimate)
