// The paper's robot, by a path relative to the workspace root, with every argument.
mm_macros::robot_model!(
    "robots/rtr_2_0.urdf",
    name = Rtr,
    drive_wheels = ["wheel_right_joint", "wheel_left_joint"],
    params = base,
);

// Friction and actuator terms switched on for a URDF (its values are 0: the URDF has no
// <dynamics>).
mm_macros::robot_model!("robots/rtr_2_0.urdf", name = RtrFriction, friction = "viscous,armature");

fn main() {
    use mm_runtime::RobotModel;
    let model = Rtr;
    let dims = model.dims();
    assert_eq!((dims.n, dims.nz), (Rtr::N, Rtr::NZ));
    assert_eq!(Rtr::PARAM_SET, mm_runtime::ParamSet::Base);
    // Two terms on each of the five actuated joints, after the 60 inertial parameters.
    assert_eq!(RtrFriction::P, 60 + 2 * 5);
    assert_eq!(RtrFriction.actuator_params().len(), 10);
    assert_eq!(RtrFriction::PARAM_NAMES[61], "wheel_right_joint.Ia");
}
