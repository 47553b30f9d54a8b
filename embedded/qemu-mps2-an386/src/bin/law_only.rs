//! The smallest firmware that flies the law: NN-NFTSMC with the flight rule's gains (built at start-up),
//! stepped forever on a state and reference read from memory, its command written back, no plant, no
//! printing. Its `.text` is what the law costs in flash (`benches/embedded.sh` prints it with `size`); it is
//! built, never run.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};

use cortex_m_rt::entry;
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::{Command, Controller, FlightRule, QuadrotorParams, Reference, State};

/// What a flight stack's estimator and commander would write, and its mixer read.
static mut STATE: State = unsafe { core::mem::zeroed() };
static mut REFERENCE: Reference = unsafe { core::mem::zeroed() };
static mut COMMAND: Command = unsafe { core::mem::zeroed() };
static mut TIME: f32 = 0.0;

#[entry]
fn main() -> ! {
    let nominal = QuadrotorParams::default();
    let gains = match NnNftsmcGains::for_vehicle(&nominal, 500.0) {
        Ok(g) => g,
        Err(_) => halt(),
    };
    let mut law = match NnNftsmc::new(&nominal, &gains) {
        Ok(l) => l,
        Err(_) => halt(),
    };
    loop {
        // SAFETY: single-threaded, no interrupts touch these.
        unsafe {
            let out = law.update(
                read_volatile(addr_of!(TIME)),
                &read_volatile(addr_of!(STATE)),
                &read_volatile(addr_of!(REFERENCE)),
            );
            write_volatile(addr_of_mut!(COMMAND), out.command);
        }
    }
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
