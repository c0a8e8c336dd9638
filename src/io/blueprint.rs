//! The recording's default Rerun blueprint, saved in the `.rrd` before the data: a large 3D
//! view of the world on the left above a short legend (what its colours and lengths mean); on
//! the right one tab per vehicle (the first [`MAX_VEHICLE_TABS`]) with its time series grouped
//! by question — height with its reference and estimate; attitude; the rotors (current, thrust,
//! ground-effect factor, height, speed); power, battery and link. A fleet adds an overview tab
//! with every vehicle's height and state of charge, and the contact events.
//!
//! It is sent as the active blueprint (`with_blueprint`): sent only as the default
//! (`with_default_blueprint`), the 0.36.3 viewer opened a 30 s fleet recording in its own
//! heuristic grid; a user's layout changes are still theirs once the file is open. The time
//! panel follows the latest data (a live run as it goes, a file from its end: press play or
//! drag the cursor to go back); the blueprint and selection panels start collapsed. The time
//! series show the whole run (rerun 0.36.3's Rust blueprint API sets no visible time range on
//! a view), and a multirotor's trail is its own entity holding the last few seconds.

use crate::sim::Simulation;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial3DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

/// Vehicles that get a tab of their own (the rest are in the overview and the 3D view).
pub const MAX_VEHICLE_TABS: usize = 12;

fn series(title: String, entities: impl IntoIterator<Item = String>) -> ContainerLike {
    TimeSeriesView::new(title).with_contents(entities).into()
}

/// One vehicle's tab.
fn vehicle_tab(
    name: &str,
    has_link: bool,
    multirotor: bool,
    charger: bool,
    nav: bool,
) -> ContainerLike {
    let s = format!("signals/{name}");
    let e = |k: &str| format!("{s}/{k}");
    let mut attitude = vec![e("pitch_rad")];
    if multirotor {
        attitude.push(e("roll_rad"));
    }
    let mut rows: Vec<ContainerLike> = vec![
        Horizontal::new([
            series("height z [m]".into(), [e("z_m")]),
            series("attitude [rad]".into(), attitude),
        ])
        .into(),
        Grid::new([
            series("rotor current [A]".into(), [e("current_a")]),
            series("rotor thrust [N]".into(), [e("thrust_n")]),
            series("ground-effect factor".into(), [e("ge_factor")]),
            series("rotor height [m]".into(), [e("rotor_height_m")]),
        ])
        .with_grid_columns(2)
        .into(),
    ];
    let mut energy = Vec::new();
    if multirotor {
        energy.push(series("power drawn [W]".into(), [e("power_draw_w")]));
        energy.push(series("state of charge".into(), [e("soc")]));
        energy.push(series(
            "battery current [A]".into(),
            [e("battery_current_a")],
        ));
        energy.push(series("position error [m]".into(), [e("position_error_m")]));
        energy.push(series("wind at the vehicle [m/s]".into(), [e("wind_m_s")]));
    }
    if nav {
        energy.push(series(
            "height: truth, filter, sensors [m]".into(),
            [e("nav_z_m")],
        ));
    }
    if has_link {
        energy.push(series("coupling k".into(), [e("coupling_k")]));
        energy.push(series("link efficiency".into(), [e("efficiency")]));
        energy.push(series("link power [W]".into(), [e("power_w")]));
    }
    if charger {
        energy.push(series("charger currents [A]".into(), [e("charger_a")]));
        energy.push(series("charger voltages [V]".into(), [e("charger_v")]));
        energy.push(series(
            "pad state, charger mode".into(),
            [e("charger_state")],
        ));
    }
    if !energy.is_empty() {
        rows.push(Grid::new(energy).with_grid_columns(3).into());
    }
    let shares: Vec<f32> = match rows.len() {
        3 => vec![1.0, 1.4, 1.0],
        _ => vec![1.0, 1.4],
    };
    Vertical::new(rows)
        .with_row_shares(shares)
        .with_name(name.to_string())
        .into()
}

/// The blueprint of a recording of `sim`.
pub fn blueprint(sim: &Simulation) -> Blueprint {
    let vehicles = sim.vehicles();
    let mut tabs: Vec<ContainerLike> = Vec::new();
    if vehicles.len() > 1 {
        let mut rows = vec![series(
            "every vehicle's height z [m]".into(),
            vehicles.iter().map(|v| format!("fleet/{}/z_m", v.name())),
        )];
        let mut shares = vec![3.0];
        let with_battery: Vec<String> = vehicles
            .iter()
            .filter(|v| v.as_multirotor().is_some_and(|q| q.battery().is_some()))
            .map(|v| format!("fleet/{}/soc", v.name()))
            .collect();
        if !with_battery.is_empty() {
            rows.push(series(
                "every vehicle's state of charge".into(),
                with_battery,
            ));
            shares.push(2.0);
        }
        rows.push(
            TextLogView::new("contacts")
                .with_contents(["events/**".to_string()])
                .into(),
        );
        shares.push(1.0);
        tabs.push(
            Vertical::new(rows)
                .with_row_shares(shares)
                .with_name("fleet")
                .into(),
        );
    }
    for v in vehicles.iter().take(MAX_VEHICLE_TABS) {
        tabs.push(vehicle_tab(
            v.name(),
            v.link().is_some(),
            v.as_multirotor().is_some(),
            v.link().is_some_and(|l| l.chain.is_some()),
            v.as_multirotor().is_some_and(|q| q.sample().nav.is_some()),
        ));
    }
    let world = Spatial3DView::new("world")
        .with_origin("world")
        .with_contents(["world/**".to_string()]);
    let legend = TextDocumentView::new("legend").with_contents(["legend".to_string()]);
    let left = Vertical::new([world.into(), legend.into()]).with_row_shares([0.8, 0.2]);
    Blueprint::new(
        Horizontal::new([left.into(), Tabs::new(tabs).into()]).with_column_shares([0.55, 0.45]),
    )
    .with_auto_views(false)
    .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
    .with_time_panel(
        TimePanel::new()
            .with_state(PanelState::Collapsed)
            .with_timeline("sim_time")
            .with_play_state(PlayState::Following),
    )
}
