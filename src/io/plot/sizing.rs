//! Paper 001's Fig. 10: hover endurance against battery capacity for a vehicle file, with the
//! best capacity and the measured point marked (`dronecoil sizing --plot`).

use crate::io::fonts;
use crate::power::sizing::{best_endurance, endurance_curve};
use crate::power::vehicle_file::SizingVehicle;

/// Draws endurance against capacity with the optimum (and the measured point) marked, as paper
/// 001's Fig. 10.
pub fn endurance(
    v: &SizingVehicle,
    path: &std::path::Path,
    range_ah: (f64, f64, f64),
) -> Result<(), String> {
    use plotters::prelude::*;
    fonts::register()?;
    let curve = endurance_curve(v, range_ah.0, range_ah.1, range_ah.2);
    if curve.is_empty() {
        return Err("the vehicle has no battery to size".into());
    }
    let best = best_endurance(v);
    let t_max = curve.iter().map(|p| p.1).fold(0.0, f64::max) * 1.15;
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{} — hover endurance vs battery capacity",
                v.file.vehicle.name
            ),
            ("sans-serif", 26),
        )
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(range_ah.0..range_ah.1, 0.0..t_max)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("nominal capacity C0 [Ah]")
        .y_desc("hover endurance t_f [min]")
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(curve.iter().copied(), BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("predicted (eqs. 3, 20, 28)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if let Some(b) = best {
        chart
            .draw_series([Circle::new(
                (b.capacity_ah, b.endurance_min),
                7,
                RED.filled(),
            )])
            .map_err(|e| e.to_string())?
            .label(format!(
                "best endurance: {:.2} Ah, {:.2} min (W = {:.2} N)",
                b.capacity_ah, b.endurance_min, b.weight_n
            ))
            .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    }
    if let (Some(m), Some(bat)) = (
        v.file.measured.and_then(|m| m.endurance_min),
        v.file.battery,
    ) {
        chart
            .draw_series([TriangleMarker::new((bat.capacity_ah, m), 9, BLACK.filled())])
            .map_err(|e| e.to_string())?
            .label(format!("measured: {:.2} Ah, {:.2} min", bat.capacity_ah, m))
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
