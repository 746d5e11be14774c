//! The one test binary (`autotests = false`): every suite is a module.

mod csg;
mod tessellate;
