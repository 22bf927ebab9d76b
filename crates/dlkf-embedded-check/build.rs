//! Puts the memory map where cortex-m-rt's link.x finds it, as `memory.x` (which must not lie in
//! the crate root, where the linker would find it first): the STM32F407's, or with the
//! `qemu-count` feature that of QEMU's MPS2-AN386 board.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let map = if env::var_os("CARGO_FEATURE_QEMU_COUNT").is_some() {
        "memory/mps2-an386.x"
    } else {
        "memory/stm32f407.x"
    };
    fs::copy(map, out.join("memory.x")).expect("the memory maps are in memory/");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory");
}
