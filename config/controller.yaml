# controller_node parameters (ROS 2 parameter file).
# Generated from monowheel_sim/config/controller.py by
#   python -m monowheel_sim.tools.generate
# The vehicle parameters (as in monowheel.yaml) are declared too; pass the same vehicle
# to both nodes, e.g. with a /** section.
/**/controller_node:
  ros__parameters:
    control_rate_hz:       100.0                  # [Hz] control updates (cmd_torque + cmd_brake) per second of sim time, clocked by the joint_states stamps (in (0, 10000])
    use_stamped_cmd_vel:   false                  # [-] subscribe cmd_vel as geometry_msgs/TwistStamped instead of Twist (true or false, read-only)
    setpoint_sync:         false                  # [-] synchronous set-points (needs use_stamped_cmd_vel): each update at a state stamped t waits until a cmd_vel stamped t or later has arrived and uses the newest stamped t or earlier, so that a set-point source that answers every state makes the closed loop deterministic under the sim's lockstep (true or false, read-only)
    cmd_timeout:           3.0                    # [s] time without a cmd_vel, in both sim time and wall time, after which the set-point goes to 0 (a smooth stop at max_deceleration); 0 disables (in [0, 3600])
    max_speed:             30.0                   # [m/s] largest forward speed set-point (larger ones are clamped) (in [0, 1000])
    max_reverse_speed:     3.0                    # [m/s] largest reverse speed set-point magnitude (in [0, 1000])
    max_acceleration:      1.5                    # [m/s^2] rate limit of the speed reference while its magnitude grows (in (0, 100])
    max_deceleration:      4.0                    # [m/s^2] rate limit of the speed reference while its magnitude shrinks (the supervisor may brake less) (in (0, 100])
    max_tracking_error:    0.5                    # [m/s] the reference never leads the measured speed by more than this (a reference governor: no windup while the supervisor limits) (in (0, 100])
    speed_kp:              1.5                    # [1/s] speed loop proportional gain: acceleration command per speed error (in [0, 1000])
    speed_ki:              0.6                    # [1/s^2] speed loop integral gain: acceleration command per integrated speed error (in [0, 1000])
    integral_limit:        1.0                    # [m/s^2] largest magnitude of the speed loop's integral term (in [0, 100])
    feed_forward:          true                   # [-] add the model feed-forward (reference acceleration, cruise couple, quasi-static tilt) to the feedback (true or false)
    frame_stiffness_ratio: 1.0                    # [1] frame loop: stiffness added to the frame pendulum by feeding the tilt error back to the wheel couple, in units of the gravity stiffness M1*g*rho1 (in [0, 100])
    slosh_damping_ratio:   0.7                    # [1] frame loop: damping ratio of the frame's swing (slosh), by feeding its rate back to the wheel couple; 0 disables (in [0, 5])
    supervisor_enabled:    true                   # [-] rider-safety supervisor: limit the tilt the speed loop may ask for and bound the couples so that the frame stays within max_frame_angle (false only to demonstrate the danger) (true or false)
    max_frame_angle:       0.7853981633974483     # [rad] largest frame swing from hanging the supervisor allows (45 deg) (in (0, 1.5708])
    supervisor_margin:     0.08726646259971647    # [rad] the supervisor's couple bound plans for max_frame_angle minus this (what the reduced frame model leaves out) (in [0, 1.5708])
    max_tilt_command:      0.5235987755982988     # [rad] largest quasi-static frame tilt the speed loop may ask for while the supervisor is on (limits acceleration and braking to what the frame can carry) (in (0, 1.5708])
    traction_control:      true                   # [-] react to the tyre leaving rolling, seen in odom against the wheel rate: in a braking skid release the brake (and engine braking), in a wheel-spin cut the drive, in flight command zero couples, then limit that couple to skid_couple_ratio times the one the tyre slid at (false only to demonstrate a skid) (true or false)
    slip_speed_threshold:  0.01                   # [m/s] the tyre slides when |odom speed along the road - R * wheel rate| (its slip speed) exceeds this (in (0, 100])
    skid_couple_ratio:     0.9                    # [1] after the tyre slid, the wheel couple that drove the slide (braking in a skid, drive in a wheel-spin) is limited to this fraction of the one in force when it began; the limit relaxes back by a factor e every 2 s (in (0, 1])
    max_loop_delay:        0.05                   # [s] largest sim time from a joint_states sample to the command computed from it taking effect; beyond it the controller holds its last couple computed from a fresh state, and beyond it for 0.2 s of sim time or beyond 3 times it (the sim outpaces the controller) it coasts with zero couples until the delay is back within it; 0 disables (in [0, 10])
    follow_vehicle:        true                   # [-] use the vehicle parameters of the node vehicle_source (read at start-up, followed through /parameter_events) instead of this node's own, which serve until they are confirmed (true or false)
    vehicle_source:        "sim_node"             # [-] node whose vehicle parameters follow_vehicle follows: a node name, relative to this node's namespace unless it starts with / (non-empty)
    reset_speed_jump:      3.0                    # [m/s] a speed change between two state samples larger than this (or time going back) is a sim reset or restart: the controller restarts from the measured state (in (0, 1000])
