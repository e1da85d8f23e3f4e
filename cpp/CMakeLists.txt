# The core (fixture laws, generators, rotations) and the robot layer (KDL models and control).
include(core.cmake)
include(intent.cmake)
include(assist.cmake)
include(robot.cmake)
include(grasp.cmake)
include(sim.cmake)
