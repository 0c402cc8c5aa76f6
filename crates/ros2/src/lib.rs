//! # shri-ros2
//!
//! ROS 2 on the wire without a ROS installation: what a shri node needs to
//! talk to ROS 2 robots over rmw_zenoh (ROS 2's zenoh middleware) and to
//! write runs that robotics tools open.
//!
//! * [`cdr`]: classic CDR (XCDR1) little endian, the serialisation of ROS 2
//!   messages on every RMW and in rosbag2/MCAP files;
//! * [`msgs`]: `sensor_msgs/msg/JointState` and
//!   `std_msgs/msg/Float64MultiArray` — what a ros2_control robot publishes
//!   and what its forward-command controllers take — with their REP-2016
//!   type hashes ([`hashes`]) and `ros2msg` definitions;
//! * [`wire`]: rmw_zenoh's key expressions, the 33-byte attachment every
//!   sample carries, the liveliness tokens ROS 2 graph tools list, GIDs;
//! * `mcap` (feature `mcap`): MCAP files with the `ros2` profile, from a
//!   run's columns.
//!
//! No zenoh here: shri-bridge-zenoh's `ros2` feature puts these on zenoh.
//! Encoding appends to a reused buffer and decoding borrows its input:
//! neither allocates per message once the buffer has grown. Every length
//! read from the wire is bounded and checked against the bytes before it
//! is used: bad input is a typed [`CdrError`], never a panic.
//!
//! The README has an example.

pub mod cdr;
pub mod hashes;
#[cfg(feature = "mcap")]
pub mod mcap;
pub mod msgs;
pub mod wire;

pub use cdr::CdrError;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
