//! The binary has its own `_start`: no C runtime start files.
fn main() {
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
    // memcpy/memset come from the C library, as on any hosted target.
    println!("cargo:rustc-link-arg-bins=-lc");
    println!("cargo:rerun-if-changed=build.rs");
}
