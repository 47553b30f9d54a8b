//! `f32` against `f64` (docs/EMBEDDING.md, "f32 against f64"): the paper's sims 1–3 with the paper's gains on
//! the paper's plant at 1 kHz, and NN-NFTSMC's flight gains on the rigid-body plant in sims 2 and 3 at 100,
//! 200, 500 and 1000 Hz. The numbers of the `f64` build are recorded below; the `f64` build must give them
//! again (to 1e-12), the `f32` build (`cargo test -p nnftsmc-core --features f32 --test precision`) within
//! the documented tolerance:
//!
//! - steady-state RMS error (final 20 s): within `STEADY_REL` of the `f64` value, or `STEADY_ABS` metres;
//! - RMSE over the run: within `RMSE_REL`;
//! - the commands' RMS over the run: thrust within `THRUST_REL`, torque norm within `TORQUE_REL`.
//!
//! `NNFTSMC_PRECISION_PRINT=1 cargo test ... -- --nocapture` prints the table (that is how the `f64` numbers
//! were recorded); `NNFTSMC_PRECISION_TRACE=dir` writes every case's command trace to `dir/<case>-<real>.txt`
//! (the page's command differences are computed from two such traces).

use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{scenario, FlightRule, QuadrotorParams, Real};

// The tolerances are about 1.2 times (steady state) to four times (RMSE) the largest difference measured
// over these cases (docs/EMBEDDING.md): f32 moves the steady state by up to 9 % (0.7 µm, paper sim 1) and
// 4 % (10 µm, rigid body), the RMSE by 2.3e-4, the thrust's RMS by 1.3e-4 and the torques' by 1.5 %.
/// Relative tolerance on the steady-state RMS error, or the absolute one [m], whichever is larger.
const STEADY_REL: f64 = 0.10;
const STEADY_ABS: f64 = 2e-6;
/// Relative tolerance on the RMSE over the run.
const RMSE_REL: f64 = 1e-3;
/// Relative tolerance on the thrust's RMS.
const THRUST_REL: f64 = 3e-4;
/// Relative tolerance on the torque norm's RMS.
const TORQUE_REL: f64 = 3e-2;

struct Case {
    name: &'static str,
    sim: u8,
    model: PlantModel,
    /// `None`: the paper's gains at 1 kHz; `Some(rate)`: the flight rule at `rate`.
    flight_rate: Option<Real>,
}

const CASES: [Case; 11] = {
    const fn paper(name: &'static str, sim: u8) -> Case {
        Case {
            name,
            sim,
            model: PlantModel::Paper,
            flight_rate: None,
        }
    }
    const fn rigid(name: &'static str, sim: u8, rate: Real) -> Case {
        Case {
            name,
            sim,
            model: PlantModel::RigidBody,
            flight_rate: Some(rate),
        }
    }
    [
        paper("paper-sim1", 1),
        paper("paper-sim2", 2),
        paper("paper-sim3", 3),
        rigid("rigid-sim2-100", 2, 100.0),
        rigid("rigid-sim2-200", 2, 200.0),
        rigid("rigid-sim2-500", 2, 500.0),
        rigid("rigid-sim2-1000", 2, 1000.0),
        rigid("rigid-sim3-100", 3, 100.0),
        rigid("rigid-sim3-200", 3, 200.0),
        rigid("rigid-sim3-500", 3, 500.0),
        rigid("rigid-sim3-1000", 3, 1000.0),
    ]
};

/// What a case gives: steady-state RMS [m], RMSE [m], RMS thrust [N], RMS torque norm [N m].
type Numbers = [f64; 4];

/// The `f64` build's numbers, in the order of `CASES`.
const F64: [Numbers; 11] = [
    [
        7.889645318633044e-6,
        0.08964055360808873,
        4.92161761035197,
        0.26408908584001023,
    ],
    [
        1.1961764186568791e-5,
        0.057023083133181204,
        4.059419222957196,
        0.1834793197795507,
    ],
    [
        9.314993251671328e-6,
        0.048014393654985756,
        5.49839460696689,
        0.14601086217338488,
    ],
    [
        0.0005039267868784642,
        0.05241356105755925,
        4.064881425539034,
        0.03505195487869064,
    ],
    [
        0.00019075833988270265,
        0.05240867897720636,
        4.06883864160839,
        0.04394692376078541,
    ],
    [
        0.00016415016101672164,
        0.05022493356992478,
        4.069521202279951,
        0.040615954502333476,
    ],
    [
        0.00017243379399166283,
        0.05020523268605011,
        4.069484671780346,
        0.04074771782835234,
    ],
    [
        0.00067634577283593,
        0.046071617677196516,
        5.504355270441076,
        0.03750411797536113,
    ],
    [
        0.0002579485555805204,
        0.04271895023756104,
        5.509988564188781,
        0.049971882862521105,
    ],
    [
        0.00022468314054958208,
        0.0424566846802563,
        5.511229640723428,
        0.04800205831930875,
    ],
    [
        0.00023634050773883438,
        0.0424279016574459,
        5.511139647233098,
        0.048244298686795646,
    ],
];

fn fly(case: &Case) -> Numbers {
    let nominal = QuadrotorParams::default();
    let sc = scenario::paper(case.sim).unwrap();
    let (gains, dt) = match case.flight_rate {
        None => (NnNftsmcGains::default(), 1e-3),
        Some(rate) => (
            // designed for the run's own sensing, a perfect state, as `simulate` designs a noiseless run
            NnNftsmcGains::for_vehicle_sensing(&nominal, rate, &SensorNoise::none()).unwrap(),
            1.0 / rate,
        ),
    };
    let mut controller = NnNftsmc::new(&nominal, &gains).unwrap();
    let mut plant = sc.plant(case.model, &nominal).unwrap();
    let config = SimConfig {
        dt,
        ..SimConfig::default()
    };
    let mut trace = std::env::var_os("NNFTSMC_PRECISION_TRACE").map(|_| String::new());
    let (mut thrust2, mut torque2, mut n) = (0.0f64, 0.0f64, 0usize);
    let summary = sim::run(&mut plant, &mut controller, &sc, &config, |s| {
        let c = &s.output.command;
        thrust2 += wide(c.thrust) * wide(c.thrust);
        torque2 += wide(c.torque.norm_squared());
        n += 1;
        if let Some(t) = trace.as_mut() {
            t.push_str(&format!(
                "{:e} {:e} {:e} {:e}\n",
                c.thrust, c.torque.x, c.torque.y, c.torque.z
            ));
        }
    })
    .unwrap();
    assert_eq!(summary.status, Status::Completed, "{}", case.name);
    if let (Some(dir), Some(t)) = (std::env::var_os("NNFTSMC_PRECISION_TRACE"), trace) {
        let real = if cfg!(feature = "f32") { "f32" } else { "f64" };
        let path = std::path::Path::new(&dir).join(format!("{}-{real}.txt", case.name));
        std::fs::write(path, t).unwrap();
    }
    let m = summary.metrics;
    [
        wide(m.steady_state_rms_norm),
        wide(m.rmse_norm),
        (thrust2 / n as f64).sqrt(),
        (torque2 / n as f64).sqrt(),
    ]
}

/// `x` in `f64` (a no-op in the `f64` build).
#[allow(clippy::useless_conversion)]
fn wide(x: Real) -> f64 {
    f64::from(x)
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn f32_flies_as_f64_within_the_documented_tolerance() {
    let print = std::env::var_os("NNFTSMC_PRECISION_PRINT").is_some();
    let mut failures = Vec::new();
    for (case, want) in CASES.iter().zip(F64) {
        let got = fly(case);
        if print {
            println!("    {:?}, // {}", got, case.name);
            let d: Vec<String> = got
                .iter()
                .zip(want)
                .map(|(&g, w)| format!("{:.2e}", relative(g, w)))
                .collect();
            println!(
                "    // relative differences from the record: {}",
                d.join(", ")
            );
            continue;
        }
        if cfg!(feature = "f32") {
            let steady = (got[0] - want[0]).abs() <= (STEADY_REL * want[0]).max(STEADY_ABS);
            let rmse = relative(got[1], want[1]) <= RMSE_REL;
            let commands =
                relative(got[2], want[2]) <= THRUST_REL && relative(got[3], want[3]) <= TORQUE_REL;
            if !(steady && rmse && commands) {
                failures.push(format!("{}: {got:?} against f64 {want:?}", case.name));
            }
        } else if got.iter().zip(want).any(|(&g, w)| relative(g, w) > 1e-12) {
            failures.push(format!(
                "{}: {got:?} against the record {want:?}",
                case.name
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
