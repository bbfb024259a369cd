//! Process glue shared by the two no_std check binaries: entry without a
//! C runtime, exit by system call, and the personality symbol the host's
//! precompiled `core` names.

/// The host's precompiled `core` carries unwind tables that name this
/// symbol; with `panic = "abort"` it is never called.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}

/// Process entry without a C runtime: align the stack as the C ABI expects
/// at a call, then run [`check`].
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[unsafe(naked)]
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    core::arch::naked_asm!("xor ebp, ebp", "and rsp, -16", "call {check}", "ud2", check = sym crate::check);
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub fn exit(status: i32) -> ! {
    // SAFETY: the exit_group system call takes one integer and never returns.
    unsafe {
        core::arch::asm!("syscall", in("rax") 231, in("rdi") status, options(noreturn));
    }
}

#[cfg(not(all(target_os = "linux", target_arch = "x86_64")))]
compile_error!(
    "the no_std link check runs on x86_64 Linux hosts; on other targets build dynreg and dynreg-runtime for a bare-metal target instead"
);
