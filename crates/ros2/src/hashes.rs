//! REP-2016 type hashes (`RIHS01_` + SHA-256 of the type description in
//! its canonical JSON form) and `ros2msg` definitions of the types shri
//! speaks, tabulated: the values the ROS 2 Jazzy/Kilted/Rolling
//! interfaces have (Humble has no type hashes: its peers put
//! [`HUMBLE_NO_HASH`] in their key expressions).
//!
//! Checked in `tests/vectors.rs` against two independent computations
//! kept in `tests/data/vectors.json`: the `rosbags` 0.11.9 typestore
//! (`Typestore.hash_rihs01`, ROS 2 Jazzy) and a re-implementation of the
//! REP-2016 algorithm (`tests/data/rihs01.py`), which agree on each and
//! reproduce `std_msgs/msg/String`'s published hash.

/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str =
    "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";

/// `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY: &str =
    "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f";

/// What a ROS 2 Humble node (rmw_zenoh ≥ 0.1) puts where the type hash
/// goes: Humble's interfaces have none.
pub const HUMBLE_NO_HASH: &str = "TypeHashNotSupported";

/// The `ros2msg` schema of `sensor_msgs/msg/JointState` as rosbag2 writes
/// it in MCAP: the `.msg` file, then each dependency's after a line of 80
/// `=` and `MSG: pkg/Name`.
pub const JOINT_STATE_DEFINITION: &str = include_str!("../data/JointState.ros2msg");

/// The `ros2msg` schema of `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY_DEFINITION: &str = include_str!("../data/Float64MultiArray.ros2msg");
