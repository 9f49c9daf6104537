/*
 * Host-only link shim for the pure no_std build of libuavtrack_policy_c.a (profile
 * `embedded`, panic = "abort"). The x86-64 Linux toolchain ships `core` precompiled with
 * unwind tables, whose DWARF data names the personality routine `rust_eh_personality`; std
 * would provide it. Nothing calls it: with panic = "abort" nothing unwinds, and the reader
 * never panics. Bare-metal targets' `core` is built with panic = "abort" and needs no shim.
 * Used by tests/test_c_abi.py only.
 */
void rust_eh_personality(void);
void rust_eh_personality(void) {}
