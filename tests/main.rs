//! The one test binary (`autotests = false`): every suite is a module.

mod convert;
mod csg;
mod csg_volume;
mod deep;
mod tessellate;
