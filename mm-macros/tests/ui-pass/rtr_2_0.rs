// The paper's robot, by a path relative to the workspace root, with every argument.
mm_macros::robot_model!(
    "robots/rtr_2_0.urdf",
    name = Rtr,
    drive_wheels = ["wheel_right_joint", "wheel_left_joint"],
    params = base,
);

fn main() {
    use mm_runtime::RobotModel;
    let model = Rtr;
    let dims = model.dims();
    assert_eq!((dims.n, dims.nz), (Rtr::N, Rtr::NZ));
    assert_eq!(Rtr::PARAM_SET, mm_runtime::ParamSet::Base);
}
