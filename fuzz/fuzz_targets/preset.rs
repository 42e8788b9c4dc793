#![no_main]
//! Fuzz target `preset`: see `kanagawa::fuzzing`.

use libfuzzer_sys::fuzz_target;

#[global_allocator]
static ALLOC: kanagawa::fuzzing::PeakAlloc = kanagawa::fuzzing::PeakAlloc;

fuzz_target!(|data: &[u8]| {
    kanagawa::fuzzing::check("preset", data);
});
