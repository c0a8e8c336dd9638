//! Paper 001's Fig. 10: hover endurance against battery capacity for a vehicle file, with the
//! best capacity and the measured point marked (`dronecoil sizing --plot`).

use super::chart::{self, Key};
use crate::power::sizing::{best_endurance, endurance_curve};
use crate::power::vehicle_file::SizingVehicle;

/// Draws endurance against capacity with the optimum (and the measured point) marked, as paper
/// 001's Fig. 10; the title names the vehicle file's vehicle.
pub fn endurance(
    v: &SizingVehicle,
    path: &std::path::Path,
    range_ah: (f64, f64, f64),
) -> Result<(), String> {
    use plotters::prelude::*;
    let curve = endurance_curve(v, range_ah.0, range_ah.1, range_ah.2);
    if curve.is_empty() {
        return Err("the vehicle has no battery to size".into());
    }
    let t_max = curve.iter().map(|p| p.1).fold(0.0, f64::max) * 1.15;
    // A mark outside the plotted capacities is left out (with its legend entry), never drawn
    // pinned to the frame.
    let shown = |c_ah: f64, t_min: f64| (range_ah.0..=range_ah.1).contains(&c_ah) && t_min <= t_max;
    let best = best_endurance(v).filter(|b| shown(b.capacity_ah, b.endurance_min));
    let measured = v
        .file
        .measured
        .and_then(|m| m.endurance_min)
        .zip(v.file.battery)
        .filter(|(m, bat)| shown(bat.capacity_ah, *m));
    let blue = RGBColor(0, 0, 255);
    let mut keys = vec![(
        Key::Line {
            color: blue,
            dashed: false,
        },
        "predicted (eqs. 3, 20, 28)".to_string(),
    )];
    if let Some(b) = best {
        keys.push((
            Key::Dot(RED),
            format!(
                "best endurance: {:.2} Ah, {:.2} min (W = {:.2} N)",
                b.capacity_ah, b.endurance_min, b.weight_n
            ),
        ));
    }
    if let Some((m, bat)) = measured {
        keys.push((
            Key::Triangle(BLACK),
            format!("measured: {:.2} Ah, {:.2} min", bat.capacity_ah, m),
        ));
    }
    chart::plain(
        path,
        (1000, 650),
        &format!(
            "{} — hover endurance vs battery capacity",
            v.file.vehicle.name
        ),
        (range_ah.0..range_ah.1, "nominal capacity C0 [Ah]"),
        (0.0..t_max, "hover endurance t_f [min]"),
        &keys,
        |chart| {
            let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
            chart
                .draw_series(LineSeries::new(curve.iter().copied(), blue.stroke_width(2)))
                .map_err(e)?;
            if let Some(b) = best {
                chart
                    .draw_series([Circle::new(
                        (b.capacity_ah, b.endurance_min),
                        7,
                        RED.filled(),
                    )])
                    .map_err(e)?;
            }
            if let Some((m, bat)) = measured {
                chart
                    .draw_series([TriangleMarker::new((bat.capacity_ah, m), 9, BLACK.filled())])
                    .map_err(e)?;
            }
            Ok(())
        },
    )
}
