-- ArduPilot scripting matrix frame (FRAME_CLASS 15), 4-DOF
-- for design 'prototype' (<short-hash>), studio <version>. Generated: do not edit by hand, re-export instead.
-- Install: copy this file to APM/scripts on the SD card, load the matching .parm
-- file, reboot (see FLASHING.md).
--
-- Motor k (from 0) is studio rotor k+1 on output k+1 (SERVO<k+1>_FUNCTION = Motor<k+1>).
-- Rotor 1 is front-right; numbering runs clockwise seen from above.
-- Axes are ArduPilot's FRD body frame: roll + right side down, pitch + nose up,
-- yaw + nose right.
--
-- Normalisation (factors = thrust fraction omega^2/omega_max^2 per unit command,
-- from the minimum-norm inverse A+ of the studio's allocation):
--   throttle: largest factor 1, so full throttle drives no motor past 1;
--     one unit = 87.685 N of upward force;
--   forward, right: one unit = 87.685 N, the same force as one
--     throttle unit, so a lean target theta (forward = -sin(pitch), lateral =
--     sin(roll), times throttle) gives horizontal/vertical force sin(theta);
--     rho = 0.2887 is the ratio reachable in every direction with
--     no rotor below zero (circle inscribed in the zero-torque force polygon);
--     the .parm bounds the lean targets to stay within it (FLASHING.md);
--   roll, pitch, yaw: each scaled so its largest |factor| is 0.5, like ArduPilot's
--     standard frames; one unit = 7.8956 / 9.117 / 8.208 N*m.
-- omega_max = 750 rad/s; hover throttle = 0.4260.
-- STABILIZE-style flight: roll, pitch, yaw and throttle only (forward/right unused).
-- The firmware re-normalises roll/pitch/yaw to 0.5 and throttle to 1 (no change here).

-- add_motor_raw(motor, roll, pitch, yaw, testing order)
MotorsMatrix:add_motor_raw(0, -0.250000, 0.500000, -0.500000, 1)
MotorsMatrix:add_motor_raw(1, -0.500000, 0.000000, 0.500000, 2)
MotorsMatrix:add_motor_raw(2, -0.250000, -0.500000, -0.500000, 3)
MotorsMatrix:add_motor_raw(3, 0.250000, -0.500000, 0.500000, 4)
MotorsMatrix:add_motor_raw(4, 0.500000, 0.000000, -0.500000, 5)
MotorsMatrix:add_motor_raw(5, 0.250000, 0.500000, 0.500000, 6)

assert(MotorsMatrix:init(6), 'studio: unable to set up 6 motors')
motors:set_frame_string('matrix prototype')
