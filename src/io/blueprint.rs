//! The recording's default Rerun blueprint, saved in the `.rrd` before the data: a large 3D
//! view of the world on the left above a short legend (what its colours and lengths mean); on
//! the right one tab per vehicle (the first [`MAX_VEHICLE_TABS`]) with a view per panel of its
//! signal table ([`crate::io::columns`]), grouped by section — motion (position or height with
//! references and estimates, attitude, heights above the surface); the rotors (current,
//! thrust, ground-effect factor, height, speed); power, battery, link and charger; the air;
//! navigation sensors and the filter. A fleet adds an overview tab with every vehicle's height
//! and state of charge, and the contact events.
//!
//! It is sent as the active blueprint (`with_blueprint`): sent only as the default
//! (`with_default_blueprint`), the 0.36.3 viewer opened a 30 s fleet recording in its own
//! heuristic grid; a user's layout changes are still theirs once the file is open. The time
//! panel follows the latest data (a live run as it goes, a file from its end: press play or
//! drag the cursor to go back); the blueprint and selection panels start collapsed. The time
//! series show the whole run (rerun 0.36.3's Rust blueprint API sets no visible time range on
//! a view), and a multirotor's trail is its own entity holding the last few seconds.

use crate::io::columns::{Layout, Section, signals_entity};
use crate::sim::{Simulation, Vehicle};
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

/// One vehicle's tab: a tab per section of its signal table (motion, rotors, energy, air,
/// navigation), each a grid of views, one view a panel (`signals/<name>/<panel>`).
fn vehicle_tab(vehicle: &Vehicle) -> ContainerLike {
    let name = vehicle.name();
    let layout = Layout::of(vehicle);
    let signals = signals_entity(name);
    let mut sections: Vec<(Section, Vec<ContainerLike>)> = Vec::new();
    for (panel, _) in layout.panels() {
        let view = series(
            panel.title.to_string(),
            [format!("{signals}/{}", panel.key)],
        );
        match sections.iter_mut().find(|(s, _)| *s == panel.section) {
            Some((_, views)) => views.push(view),
            None => sections.push((panel.section, vec![view])),
        }
    }
    sections.sort_by_key(|(s, _)| *s);
    let tabs: Vec<ContainerLike> = sections
        .into_iter()
        .map(|(section, views)| {
            // Two columns up to four views, three beyond: each plot stays readable.
            let columns = if views.len() <= 4 { 2 } else { 3 }.min(views.len()) as u32;
            Grid::new(views)
                .with_grid_columns(columns)
                .with_name(section.title())
                .into()
        })
        .collect();
    Tabs::new(tabs).with_name(name.to_string()).into()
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
        tabs.push(vehicle_tab(v));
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
