#pragma once
/// \file nodes.hpp
/// The three processes of the distributed runtime as classes (the binaries are thin mains),
/// one header each:
///   HalNode         — devices ↔ bus: joint state out, joint torque in, gamepad out, DENSO.
///   WamControlNode  — twist → joint velocity → PID at the arm's rate, with the safety rules.
///   FixtureNode     — each input tick: gamepad → φ, palm pose + target set → δ*, v → bus.
#include "psvf/bus/fixture_node.hpp"
#include "psvf/bus/hal_node.hpp"
#include "psvf/bus/wam_control_node.hpp"
