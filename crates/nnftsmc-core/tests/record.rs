//! The record layout (`record`) gives the batch the columns and rows it always had, and each series' columns
//! hold that series' values.

use nnftsmc_core::batch::{self, COLUMNS, WIDTH};
use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::record::{Series, BATCH, RECORD};
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::sim::{self, Sample, SimConfig};
use nnftsmc_core::{scenario, QuadrotorParams, Real};

/// Half a second of sim 3 flown by the NN-NFTSMC, whose diagnostics have every term.
fn samples() -> Vec<Sample> {
    let nominal = QuadrotorParams::default();
    let sc = scenario::paper(3).unwrap();
    let mut plant = AnyPlant::new(PlantModel::Paper, sc.plant_params(&nominal).unwrap()).unwrap();
    let gains = AnyGains::default_for(ControllerKind::NnNftsmc);
    let mut controller = AnyController::new(&nominal, &gains).unwrap();
    let config = SimConfig {
        duration: Some(0.5),
        ..SimConfig::default()
    };
    let mut out = Vec::new();
    sim::run(&mut plant, &mut controller, &sc, &config, |s| out.push(*s)).unwrap();
    out
}

#[test]
fn the_batch_columns_are_the_published_ones() {
    let published = [
        "t",
        "x",
        "y",
        "z",
        "vx",
        "vy",
        "vz",
        "roll",
        "pitch",
        "yaw",
        "roll_rate",
        "pitch_rate",
        "yaw_rate",
        "x_ref",
        "y_ref",
        "z_ref",
        "yaw_ref",
        "thrust",
        "torque_roll",
        "torque_pitch",
        "torque_yaw",
        "roll_cmd",
        "pitch_cmd",
        "yaw_cmd",
        "saturated",
    ];
    assert_eq!(COLUMNS, published);
    assert_eq!(WIDTH, 25);
}

/// The row as the batch wrote it, field by field, before the layout moved to `record`.
fn row_by_hand(sample: &Sample) -> [Real; WIDTH] {
    let s = &sample.state;
    let r = &sample.reference;
    let c = &sample.output.command;
    let a = &sample.output.diagnostics.attitude_command;
    [
        sample.t,
        s.position.x,
        s.position.y,
        s.position.z,
        s.velocity.x,
        s.velocity.y,
        s.velocity.z,
        s.attitude.x,
        s.attitude.y,
        s.attitude.z,
        s.attitude_rate.x,
        s.attitude_rate.y,
        s.attitude_rate.z,
        r.position.x,
        r.position.y,
        r.position.z,
        r.yaw,
        c.thrust,
        c.torque.x,
        c.torque.y,
        c.torque.z,
        a.x,
        a.y,
        a.z,
        Real::from(u8::from(sample.saturated)),
    ]
}

#[test]
fn a_batch_row_is_the_sample_field_by_field_bit_for_bit() {
    for s in samples() {
        let (got, want) = (batch::row(&s), row_by_hand(&s));
        assert!(got
            .iter()
            .zip(&want)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn a_series_columns_hold_its_values() {
    let samples = samples();
    for series in RECORD.iter().chain(&BATCH) {
        for (k, column) in series.columns().iter().enumerate() {
            let at = COLUMNS.iter().position(|c| c == column).unwrap();
            for s in &samples {
                assert_eq!(
                    series.values(s)[k].to_bits(),
                    batch::row(s)[at].to_bits(),
                    "{series:?}"
                );
            }
        }
    }
}

#[test]
fn the_record_keeps_every_diagnostic_term_and_the_state() {
    let s = samples()[100];
    let d = &s.output.diagnostics;
    let value = |name: &str| {
        let series = RECORD.iter().find(|x| x.name() == name).unwrap();
        series.values(&s)
    };
    assert_eq!(
        value("position.eta_hat"),
        <[Real; 3]>::from(d.position.eta_hat)
    );
    assert_eq!(
        value("attitude.observer_estimate"),
        <[Real; 3]>::from(d.attitude.observer_estimate)
    );
    assert_eq!(
        value("disturbance_angular"),
        <[Real; 3]>::from(s.disturbance.angular)
    );
    assert_eq!(
        value("controller_position_ref"),
        <[Real; 3]>::from(s.controller_reference.position)
    );
    assert_eq!(
        value("attitude_ref"),
        [d.attitude_command.x, d.attitude_command.y, s.reference.yaw]
    );
    assert_eq!(Series::Saturated.width(), 1);
    assert!(Series::Saturated.is_flag());
}
