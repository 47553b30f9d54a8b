//! The flight law on a Cortex-M4F, in QEMU's `mps2-an386`: `no_std`, `no_main`, the core in `f32`.
//!
//! Two flights through the core's own closed loop (`sim::run`, allocation-free), each control step timed:
//!
//! - **flight configuration**: NN-NFTSMC with the flight rule's gains for Set A at 500 Hz (the Crazyflie's
//!   attitude rate), on the rigid-body plant (rotor lag and limits), the paper's sim 3 (circle, +15 % mass and
//!   inertia, disturbances), 80 s;
//! - **paper configuration**: NN-NFTSMC with the paper's gains at 1 kHz on the paper's plant, sim 3, 80 s.
//!
//! Instructions are counted with SysTick on the core clock while QEMU runs with `-icount shift=0` (one
//! instruction per nanosecond of virtual time, so the count is deterministic); the ticks per instruction are
//! calibrated at start-up on a loop of known length, and the cost of reading SysTick is subtracted. Every
//! 500th step the stack below the caller is painted before the step and scanned after it (high-water mark).
//! The cost of each transcendental the laws call is measured the same way. Results go out through
//! semihosting; `benches/embedded.sh` builds and runs it, `docs/EMBEDDING.md` reports it.
#![no_std]
#![no_main]

use core::arch::asm;
use core::mem::size_of;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{
    math, scenario, ControlOutput, Controller, FlightRule, QuadrotorParams, Real, Reference, State,
};

/// Stack painted below the caller before a sampled step [bytes].
const PAINT: usize = 32 * 1024;
const PATTERN: u32 = 0xDEAD_BEEF;
/// One step in this many has its stack measured.
const STACK_EVERY: usize = 500;

/// SysTick ticks between two reads (it counts down, 24 bits).
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// How instructions relate to ticks, and the cost of a measurement itself.
#[derive(Clone, Copy)]
struct Clock {
    /// Instructions per SysTick tick (QEMU's `-icount shift=0` and the board's 25 MHz core clock: 40).
    per_tick: f32,
    /// Ticks two back-to-back reads take.
    overhead: f32,
}

impl Clock {
    fn calibrate() -> Self {
        // `subs; bne` is 2 instructions an iteration
        const LOOPS: u32 = 1_000_000;
        let t0 = SYST::get_current();
        unsafe {
            asm!("2:", "subs {0}, #1", "bne 2b", inout(reg) LOOPS => _, options(nomem, nostack));
        }
        let t1 = SYST::get_current();
        let ticks = elapsed(t0, t1) as f32;
        let mut overhead = 0.0;
        for _ in 0..64 {
            let a = SYST::get_current();
            let b = SYST::get_current();
            overhead += elapsed(a, b) as f32;
        }
        Self {
            per_tick: (2 * LOOPS) as f32 / ticks,
            overhead: overhead / 64.0,
        }
    }

    fn instructions(&self, ticks: u32) -> f32 {
        (ticks as f32 - self.overhead).max(0.0) * self.per_tick
    }
}

/// Per-step statistics.
#[derive(Default)]
struct Stats {
    n: u32,
    sum: f32,
    max: f32,
}

impl Stats {
    fn push(&mut self, x: f32) {
        self.n += 1;
        self.sum += x;
        self.max = self.max.max(x);
    }
    fn mean(&self) -> f32 {
        self.sum / self.n.max(1) as f32
    }
}

/// Paints `PAINT` bytes below the current stack pointer (minus a margin for this function's own frame).
#[inline(never)]
fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let top = sp - 64;
    let mut p = top - PAINT;
    while p < top {
        unsafe { core::ptr::write_volatile(p as *mut u32, PATTERN) };
        p += 4;
    }
}

/// Bytes of stack below `caller_sp` that something wrote since [`paint`].
#[inline(never)]
fn high_water(caller_sp: usize) -> usize {
    let top = caller_sp - 64;
    let mut p = top - PAINT;
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PATTERN {
        p += 4;
    }
    caller_sp - p
}

/// The step, never inlined: its frames lie below the stack pointer read before the call, so the painted
/// region sees all of them.
#[inline(never)]
fn step<C: Controller>(c: &mut C, t: Real, state: &State, reference: &Reference) -> ControlOutput {
    c.update(t, state, reference)
}

/// A controller whose every update is timed (and every `STACK_EVERY`th stack-measured).
struct Timed<C> {
    inner: C,
    clock: Clock,
    steps: Stats,
    stack: usize,
    k: usize,
}

impl<C: Controller> Controller for Timed<C> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let sampled = self.k.is_multiple_of(STACK_EVERY);
        let sp = cortex_m::register::msp::read() as usize;
        if sampled {
            paint();
        }
        let t0 = SYST::get_current();
        let out = step(&mut self.inner, t, state, reference);
        let t1 = SYST::get_current();
        if sampled {
            self.stack = self.stack.max(high_water(sp));
        }
        self.steps.push(self.clock.instructions(elapsed(t0, t1)));
        self.k += 1;
        out
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn set_saturated(&mut self, saturated: bool) {
        self.inner.set_saturated(saturated);
    }
}

/// Flies `controller` on `plant` through sim 3 at `rate` and prints what it cost.
fn fly(label: &str, clock: Clock, controller: NnNftsmc, mut plant: AnyPlant, rate: Real) {
    let sim3 = scenario::paper(3).unwrap();
    let config = SimConfig {
        dt: 1.0 / rate,
        ..SimConfig::default()
    };
    let mut timed = Timed {
        inner: controller,
        clock,
        steps: Stats::default(),
        stack: 0,
        k: 0,
    };
    let summary = sim::run(&mut plant, &mut timed, &sim3, &config, |_| {}).unwrap();
    let completed = summary.status == Status::Completed;
    let m = &summary.metrics;
    hprintln!(
        "RESULT {} rate_hz={} steps={} completed={} instructions_mean={:.0} instructions_max={:.0} stack_bytes={} controller_bytes={} steady_rms_m={:e} steady_rms_bits={:08x} rmse_bits={:08x}",
        label,
        rate,
        summary.steps,
        completed,
        timed.steps.mean(),
        timed.steps.max,
        timed.stack,
        size_of::<NnNftsmc>(),
        m.steady_state_rms_norm,
        m.steady_state_rms_norm.to_bits(),
        m.rmse_norm.to_bits(),
    );
}

/// Mean instructions of one call of `f` over arguments spread across `[lo, hi]`.
fn cost(clock: Clock, lo: Real, hi: Real, f: impl Fn(Real) -> Real) -> f32 {
    const N: usize = 64;
    let mut total = 0.0;
    let mut sink = 0.0;
    for i in 0..N {
        let x = lo + (hi - lo) * (i as Real + 0.5) / N as Real;
        let x = core::hint::black_box(x);
        let t0 = SYST::get_current();
        let y = f(x);
        let t1 = SYST::get_current();
        sink += core::hint::black_box(y);
        total += clock.instructions(elapsed(t0, t1));
    }
    core::hint::black_box(sink);
    total / N as f32
}

fn sin_plus_cos(x: Real) -> Real {
    let (s, c) = math::sin_cos(x);
    s + c
}

#[entry]
fn main() -> ! {
    let mut p = cortex_m::Peripherals::take().unwrap();
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00FF_FFFF);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    let clock = Clock::calibrate();
    hprintln!(
        "CLOCK instructions_per_tick={:.3} read_overhead_ticks={:.2}",
        clock.per_tick,
        clock.overhead
    );

    let costs = [
        ("powf", cost(clock, 0.01, 3.0, |x| math::powf(x, 1.25))),
        ("tanh", cost(clock, -3.0, 3.0, math::tanh)),
        ("exp", cost(clock, -8.0, 0.0, math::exp)),
        ("ln", cost(clock, 0.01, 3.0, math::ln)),
        // attitude angles (within ±π/4: no range reduction) and any angle
        ("sin_cos(|x|<0.5)", cost(clock, -0.5, 0.5, sin_plus_cos)),
        ("sin_cos(|x|<3)", cost(clock, -3.0, 3.0, sin_plus_cos)),
        ("atan", cost(clock, -3.0, 3.0, math::atan)),
        ("atan2", cost(clock, -3.0, 3.0, |x| math::atan2(x, 0.7))),
        ("asin", cost(clock, -0.9, 0.9, math::asin)),
        ("sqrt", cost(clock, 0.01, 9.0, math::sqrt)),
    ];
    for (name, c) in costs {
        hprintln!("COST {} instructions={:.0}", name, c);
    }

    let nominal = QuadrotorParams::default();
    let sim3 = scenario::paper(3).unwrap();

    let rate = 500.0;
    let flight = NnNftsmc::new(
        &nominal,
        // a noiseless run: designed for a perfect state, as `simulate` and tests/precision.rs design it
        &NnNftsmcGains::for_vehicle_sensing(&nominal, rate, &SensorNoise::none()).unwrap(),
    )
    .unwrap();
    let plant = sim3.plant(PlantModel::RigidBody, &nominal).unwrap();
    fly("flight", clock, flight, plant, rate);

    let paper = NnNftsmc::new(&nominal, &NnNftsmcGains::default()).unwrap();
    let plant = sim3.plant(PlantModel::Paper, &nominal).unwrap();
    fly("paper", clock, paper, plant, 1000.0);

    hprintln!("DONE");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("PANIC {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
