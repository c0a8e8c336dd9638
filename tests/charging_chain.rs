//! The regulated charging chain against closed forms and conservation: the series–series link
//! at a constant primary current, the delivered power off the pad's axis, CC/CV charging to
//! termination on the bench, every element's energy, and the equivalent-circuit pack against
//! paper 001's eq. 20 for MR6.

mod common;

use dronecoil::power::battery::DischargeLaw;
use dronecoil::power::pack::{Pack, PackSpec};
use dronecoil::wpt::charger::{
    BatteryView, ChargerMode, ChargerSpec, CoilData, InverterSpec, PadState, RegulatedChain,
};
use dronecoil::wpt::coil::{Coil, mutual, pose};

fn coils() -> (Coil, Coil) {
    let root = common::root();
    (
        Coil::load(&root.join("models/coils/paper_tx.toml")).unwrap(),
        Coil::load(&root.join("models/coils/paper_rx.toml")).unwrap(),
    )
}

fn data(c: &Coil) -> CoilData {
    CoilData::from(c)
}

/// A 4S pack at rest at 3.8 V a cell, R0 = 50 mΩ, no load.
fn resting_pack() -> BatteryView {
    BatteryView {
        source_v: 15.2,
        ocv_v: 15.2,
        r0_ohm: 0.05,
        load_a: 0.0,
        cells_series: 4,
    }
}

/// The chain's steady state at `m_h` (three evaluations, each a whole soft start long).
fn steady(
    chain: &mut RegulatedChain,
    tx: &Coil,
    rx: &Coil,
    m_h: f64,
) -> dronecoil::wpt::charger::ChainSample {
    let k = m_h / (tx.inductance_h * rx.inductance_h).sqrt();
    let mut s = Default::default();
    for _ in 0..3 {
        s = chain.evaluate(
            &[m_h],
            &[k],
            &[data(tx)],
            &[0.0],
            &data(rx),
            &resting_pack(),
            chain.inverter.soft_start_s,
        );
    }
    s
}

#[test]
fn at_its_primary_current_the_link_delivers_the_series_series_closed_form() {
    let (tx, rx) = coils();
    let m = mutual(&tx, &rx, &pose(0.1, 0.0, 0.0));
    let w = tx.omega_rad_s;
    let (r1, r2) = (tx.spec.resistance_ohm, rx.spec.resistance_ohm);
    for charger in [
        ChargerSpec::default(),
        ChargerSpec {
            cc_current_a: 2.0,
            diode_drop_v: 0.0,
            ..Default::default()
        },
    ] {
        let mut chain = RegulatedChain::new(InverterSpec::default(), charger, 0.02, 1);
        let s = steady(&mut chain, &tx, &rx, m);
        assert_eq!(s.pad_state, PadState::On);
        // The rectifier's input is the load R_L = V_ac / I2, V_ac = 2√2/π·(V_dc + 2 V_d).
        let a = 2.0 * std::f64::consts::SQRT_2 / std::f64::consts::PI;
        let v_ac = a * (s.v_dc_v + 2.0 * charger.diode_drop_v);
        let i2 = s.p_receiver_w / v_ac;
        let rl = v_ac / i2;
        let wm = w * m.abs();
        let p_l = (wm * s.i1_a).powi(2) * rl / (r2 + rl).powi(2);
        let eta = wm * wm * rl / ((r2 + rl) * (r1 * (r2 + rl) + wm * wm));
        assert!(
            (s.p_receiver_w / p_l - 1.0).abs() < 1e-6,
            "{} vs {p_l}",
            s.p_receiver_w
        );
        let eta_chain = s.p_receiver_w / s.p_pad_w;
        assert!((eta_chain / eta - 1.0).abs() < 1e-6, "{eta_chain} vs {eta}");
        // The inverter's output from its voltage, Re(V1·I1), is what the pad passes on.
        assert!((s.p_inverter_out_w / s.p_pad_w - 1.0).abs() < 1e-6);
        assert!((s.v_dc_v - charger.dc_link_v).abs() < 1e-9);
    }
}

#[test]
fn off_the_axis_the_delivered_power_never_exceeds_the_aligned_and_i1_stays_within_its_limit() {
    let (tx, rx) = coils();
    let inv = InverterSpec::default();
    let aligned = {
        let mut c = RegulatedChain::new(inv, ChargerSpec::default(), 0.02, 1);
        steady(&mut c, &tx, &rx, mutual(&tx, &rx, &pose(0.1, 0.0, 0.0)))
    };
    assert!(aligned.p_battery_in_w > 60.0, "{aligned:?}");
    let mut states = Vec::new();
    for i in 0..=50 {
        let off = 0.25 * i as f64 / 50.0;
        let m = mutual(&tx, &rx, &pose(0.1, off, 0.0));
        let mut c = RegulatedChain::new(inv, ChargerSpec::default(), 0.02, 1);
        let s = steady(&mut c, &tx, &rx, m);
        assert!(
            s.p_battery_in_w <= 1.05 * aligned.p_battery_in_w,
            "offset {off}: {} W against {} W aligned",
            s.p_battery_in_w,
            aligned.p_battery_in_w
        );
        assert!(
            s.i1_a <= inv.current_limit_a + 1e-9,
            "offset {off}: I1 {}",
            s.i1_a
        );
        assert!(
            s.v1_max_v
                <= 2.0 * std::f64::consts::SQRT_2 / std::f64::consts::PI * inv.bus_voltage_v + 1e-9
        );
        states.push(s.pad_state);
    }
    // Far enough off, the pad runs at its limit and delivers less; farther, it is off.
    assert!(states.contains(&PadState::Limited), "{states:?}");
    assert!(states.contains(&PadState::Off), "{states:?}");
}

#[test]
fn a_pack_charges_at_constant_current_then_constant_voltage_then_terminates() {
    // The bench's pack made small (0.5 Ah, CC 1.5 A = 3 C, termination C/20) to charge in
    // about 20 simulated minutes.
    let world = common::load(
        "bench_charge.toml",
        &[
            ("duration_s", "2400"),
            ("vehicle.bench.battery.capacity_ah", "0.5"),
            ("vehicle.bench.receiver.charger.cc_current_a", "1.5"),
            (
                "vehicle.bench.receiver.charger.termination_current_a",
                "0.025",
            ),
        ],
    );
    let mut sim = dronecoil::Simulation::new(&world).unwrap();
    let cv_v = 4.0 * 4.10;
    let mut modes = Vec::new();
    let mut v_max: f64 = 0.0;
    let mut books = [0.0_f64; 2];
    let mut last_i_ch = 0.0;
    let dt = sim.dt_s();
    let mut done_at = None;
    let bench = sim.vehicle_id("bench").unwrap();
    while sim.time_s() < 2400.0 {
        sim.step().unwrap();
        let v = sim.vehicle_by_id(bench).unwrap();
        let chain = v.link().and_then(|l| l.chain).unwrap();
        let pack = v.as_bench().unwrap().battery().unwrap();
        v_max = v_max.max(pack.terminal_v());
        if modes.last() != Some(&chain.charger_mode) {
            modes.push(chain.charger_mode);
        }
        if chain.charger_mode == ChargerMode::ConstantCurrent {
            assert!((chain.i_charge_a - 1.5).abs() < 1e-6);
        }
        if chain.charger_mode == ChargerMode::ConstantVoltage {
            assert!(
                chain.i_charge_a <= last_i_ch + 1e-3,
                "the CV current tapers"
            );
        }
        last_i_ch = chain.i_charge_a;
        if chain.charger_mode == ChargerMode::Done && done_at.is_none() {
            done_at = Some((sim.time_s(), pack.soc()));
        }
        books[0] += chain.p_battery_in_w * dt;
        books[1] = pack.ledger_j()[1];
    }
    let cc = modes
        .iter()
        .position(|m| *m == ChargerMode::ConstantCurrent)
        .unwrap();
    let cv = modes
        .iter()
        .position(|m| *m == ChargerMode::ConstantVoltage)
        .unwrap();
    let done = modes.iter().position(|m| *m == ChargerMode::Done).unwrap();
    assert!(cc < cv && cv < done, "{modes:?}");
    let (t_done, soc_done) = done_at.unwrap();
    eprintln!(
        "CC/CV: {modes:?}, terminated at {t_done:.1} s, state of charge {soc_done:.4}, highest terminal {v_max:.4} V (CV {cv_v} V)"
    );
    assert!(
        soc_done > 0.95 && soc_done <= 1.0,
        "terminated at {soc_done} ({t_done} s)"
    );
    assert!(v_max <= cv_v + 4.0 * 0.010, "{v_max} V against {cv_v} V");
    // What the charger put out is what the pack took in, within 0.1 %.
    assert!((books[0] / books[1] - 1.0).abs() < 1e-3, "{books:?}");
}

#[test]
fn every_element_of_the_chain_balances_its_energy() {
    let world = common::load("bench_charge.toml", &[("duration_s", "60")]);
    let mut sim = dronecoil::Simulation::new(&world).unwrap();
    let dt = sim.dt_s();
    let mut e = [0.0_f64; 12];
    let bench = sim.vehicle_id("bench").unwrap();
    let pack0 = sim
        .vehicle_by_id(bench)
        .unwrap()
        .as_bench()
        .unwrap()
        .battery()
        .unwrap()
        .clone();
    while sim.time_s() < 60.0 {
        sim.step().unwrap();
        let c = sim
            .vehicle_by_id(bench)
            .unwrap()
            .link()
            .and_then(|l| l.chain)
            .unwrap();
        for (acc, p) in e.iter_mut().zip([
            c.p_bus_w,
            c.loss_inverter_w,
            c.p_pad_w,
            c.loss_pads_w,
            c.loss_receiver_w,
            c.p_receiver_w,
            c.loss_rectifier_w,
            c.p_dc_w,
            c.loss_charger_w,
            c.p_battery_in_w,
            c.p_inverter_out_w,
            0.0,
        ]) {
            *acc += p * dt;
        }
    }
    let [
        bus,
        inv,
        pad,
        pads,
        rx,
        rect_in,
        rect,
        dc,
        chg,
        bat,
        inv_out,
        _,
    ] = e;
    let close = |a: f64, b: f64, what: &str| {
        assert!((a / b - 1.0).abs() < 1e-3, "{what}: {a} J against {b} J");
    };
    close(bus, inv + pad, "bus = inverter losses + pads");
    close(inv_out, pad, "the inverters' Re(V1·I1) = the pads' input");
    close(
        pad,
        pads + rx + rect_in,
        "pads = their losses + receiver coil + rectifier",
    );
    close(rect_in, rect + dc, "rectifier = its diodes + the DC link");
    close(dc, chg + bat, "DC link = charger losses + its output");
    // The pack: its terminals against its chemistry and resistances, with the chemistry from
    // the closed-form integral of V_oc over the state of charge it counted.
    let v = sim.vehicle("bench").unwrap();
    let pack = match v.as_bench().unwrap().battery().unwrap() {
        dronecoil::power::onboard::Onboard::Circuit { pack, .. } => pack.clone(),
        _ => unreachable!(),
    };
    let b = pack.books();
    close(
        b.terminal_in_j,
        bat,
        "charger output = the pack's terminals",
    );
    close(
        b.terminal_in_j,
        b.chemical_in_j + b.r0_loss_j + b.rc_in_j,
        "terminals = chemistry + R0 + RC",
    );
    let soc0 = match pack0 {
        dronecoil::power::onboard::Onboard::Circuit { pack, .. } => pack.soc(),
        _ => unreachable!(),
    };
    let chem = 4.0 * 2.2 * 3600.0 * dronecoil::power::pack::cell_ocv_integral(soc0, pack.soc());
    close(b.chemical_in_j, chem, "chemistry = C·∫V_oc ds");
}

#[test]
fn the_equivalent_circuit_hovers_mr6_as_long_as_eq_20_within_five_per_cent() {
    // MR6 (DJI F550, paper 001 Table 4): 4S 9 Ah, discharged to 60 %, 468.5 W in hover
    // (`dronecoil sizing models/vehicles/mr6_dji_f550.toml`: eq. 20 gives 9.99 min).
    let (power_w, capacity_ah, k) = (468.523, 9.0, 0.6);
    let law = DischargeLaw::lipo(4, 26.0);
    let t_law_min = law.time_h(power_w, k * capacity_ah) * 60.0;
    assert!((t_law_min - 9.99).abs() < 0.05, "{t_law_min}");
    let mut pack = Pack::new(PackSpec {
        cells_series: 4,
        cells_parallel: 1,
        capacity_ah,
        cutoff_cell_v: 3.0,
        initial_soc: 1.0,
    });
    let dt = 0.01;
    let mut t = 0.0;
    while pack.soc() > 1.0 - k {
        pack.step(power_w, 0.0, dt).unwrap();
        t += dt;
    }
    let t_min = t / 60.0;
    let off = t_min / t_law_min - 1.0;
    eprintln!(
        "MR6 hover: circuit {t_min:.2} min, eq. 20 {t_law_min:.2} min ({:+.1} %)",
        off * 100.0
    );
    assert!(
        off.abs() < 0.05,
        "circuit {t_min:.2} min, eq. 20 {t_law_min:.2} min ({:+.1} %)",
        off * 100.0
    );
}

#[test]
fn a_detuned_receiver_and_a_coupled_neighbour_pad_cost_the_inverter_voltage_and_current() {
    let (tx, rx) = coils();
    let m = mutual(&tx, &rx, &pose(0.1, 0.0, 0.0));
    let k = m / (tx.inductance_h * rx.inductance_h).sqrt();
    let view = resting_pack();
    let run = |rx_data: CoilData, pads: usize, cross_h: f64| {
        let inv = InverterSpec::default();
        let mut c = RegulatedChain::new(inv, ChargerSpec::default(), 0.02, pads);
        let mh = vec![m; pads];
        let ks = vec![k; pads];
        let data = vec![data(&tx); pads];
        let mut cross = vec![0.0; pads * pads];
        if pads == 2 {
            cross[1] = cross_h;
            cross[2] = cross_h;
        }
        let mut s = Default::default();
        for _ in 0..3 {
            s = c.evaluate(&mh, &ks, &data, &cross, &rx_data, &view, inv.soft_start_s);
        }
        s
    };
    let tuned = run(data(&rx), 1, 0.0);
    // The receiver tuned 5 % low: its reactance needs more induced voltage for the same power.
    let mut detuned_rx = data(&rx);
    detuned_rx.omega0_rad_s *= 0.95;
    let x2 = detuned_rx.reactance_ohm(tx.omega_rad_s);
    assert!(
        x2 > 0.0
            && (x2 / (tx.omega_rad_s * rx.inductance_h) - (1.0 - 0.95f64.powi(2))).abs() < 1e-12
    );
    let detuned = run(detuned_rx, 1, 0.0);
    assert!(
        detuned.i1_a > 1.01 * tuned.i1_a,
        "detuned I1 {} A against {} A",
        detuned.i1_a,
        tuned.i1_a
    );
    assert!(
        (detuned.p_battery_in_w - tuned.p_battery_in_w).abs() < 1e-6,
        "same demand met"
    );
    assert!(detuned.p_inverter_out_w > tuned.p_inverter_out_w - 1e-9);
    // Two pads under one receiver, coupled to each other by 10 µH: each inverter sees the
    // neighbour's reactive voltage, so its output voltage rises; the real power does not.
    let apart = run(data(&rx), 2, 0.0);
    let coupled = run(data(&rx), 2, 10e-6);
    // Tuned pads: V1 is real apart; the neighbour adds jω·M12·I1 in quadrature.
    let x = tx.omega_rad_s * 10e-6 * coupled.i1_a;
    let expected = (apart.v1_max_v.powi(2) + x * x).sqrt();
    assert!(
        (coupled.v1_max_v / expected - 1.0).abs() < 1e-9,
        "{} V against {expected} V",
        coupled.v1_max_v
    );
    assert!((coupled.p_inverter_out_w / apart.p_inverter_out_w - 1.0).abs() < 1e-9);
    // Two pads share the induced voltage: each carries half the current of one.
    assert!((apart.i1_a / tuned.i1_a - 0.5).abs() < 1e-9);
}
