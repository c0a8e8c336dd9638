//! Reading `.rrd` recordings back with rerun's own decoder, for the recording tests: rows per
//! entity, the blueprint's entities and view names, component instances, series names.
#![allow(dead_code)]

use dronecoil::io::record::rerun;
use std::collections::BTreeMap;
use std::path::Path;

/// Decodes an `.rrd` file with rerun's own decoder and returns, per entity path, the number of
/// rows logged on the `sim_time` timeline (static rows are not counted).
pub fn entity_row_counts(path: &Path) -> std::collections::BTreeMap<String, usize> {
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("the recording opens");
    let reader = std::io::BufReader::new(file);
    let mut counts = std::collections::BTreeMap::new();
    let decoder = DecoderApp::decode_eager(reader).expect("the recording decodes");
    for msg in decoder {
        let msg = msg.expect("the recording decodes");
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg {
            if store.kind() != rerun::StoreKind::Recording {
                continue;
            }
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("the recording decodes");
            if chunk.is_static() {
                counts.entry(chunk.entity_path().to_string()).or_insert(0);
                continue;
            }
            *counts.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
        }
    }
    counts
}

/// The entity paths of the blueprint stored in an `.rrd` file (`viewport`, `container/<id>`,
/// `view/<id>`, panels), decoded with rerun's own decoder.
pub fn blueprint_entities(path: &Path) -> std::collections::BTreeSet<String> {
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("the recording opens");
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("the recording decodes");
    let mut out = std::collections::BTreeSet::new();
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg.expect("the recording decodes")
            && store.kind() == rerun::StoreKind::Blueprint
        {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("the recording decodes");
            out.insert(chunk.entity_path().to_string());
        }
    }
    out
}

/// Decodes an `.rrd` file and returns, per entity path of the recording (not the blueprint),
/// the instances logged of each component (`"Mesh3D:vertex_positions"` → the vertices, summed
/// over every row, static or not).
pub fn component_instance_counts(
    path: &Path,
) -> std::collections::BTreeMap<String, std::collections::BTreeMap<String, usize>> {
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("the recording opens");
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("the recording decodes");
    let mut out: std::collections::BTreeMap<String, std::collections::BTreeMap<String, usize>> =
        Default::default();
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg.expect("the recording decodes")
            && store.kind() == rerun::StoreKind::Recording
        {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("the recording decodes");
            let entity = out.entry(chunk.entity_path().to_string()).or_default();
            for d in chunk.component_descriptors() {
                let n = chunk
                    .raw_component_array(d.component)
                    .map_or(0, |a| a.len());
                *entity.entry(d.component.to_string()).or_insert(0) += n;
            }
        }
    }
    out
}

/// The names of the views in the blueprint stored in an `.rrd` file (their `display_name`).
pub fn blueprint_view_names(path: &Path) -> std::collections::BTreeSet<String> {
    use rerun::external::arrow::array::{Array, StringArray};
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("the recording opens");
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("the recording decodes");
    let mut out = std::collections::BTreeSet::new();
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg.expect("the recording decodes")
            && store.kind() == rerun::StoreKind::Blueprint
        {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("the recording decodes");
            for d in chunk.component_descriptors() {
                if d.component.as_str() != "ViewBlueprint:display_name" {
                    continue;
                }
                if let Some(a) = chunk.raw_component_array(d.component)
                    && let Some(names) = a.as_any().downcast_ref::<StringArray>()
                {
                    out.extend(names.iter().flatten().map(str::to_string));
                }
            }
        }
    }
    out
}

/// The series names of each entity of the recording (its static `SeriesLines:names`), in order.
pub fn series_names(path: &Path) -> BTreeMap<String, Vec<String>> {
    use rerun::external::arrow::array::{Array, ListArray, StringArray};
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).expect("the recording opens");
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("the recording decodes");
    let mut out = BTreeMap::new();
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg.expect("a message decodes")
            && store.kind() == rerun::StoreKind::Recording
        {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk decodes");
            for d in chunk.component_descriptors() {
                if d.component.as_str() != "SeriesLines:names" {
                    continue;
                }
                let Some(a) = chunk.raw_component_array(d.component) else {
                    continue;
                };
                let names: Vec<String> = if let Some(s) = a.as_any().downcast_ref::<StringArray>() {
                    s.iter().flatten().map(str::to_string).collect()
                } else if let Some(l) = a.as_any().downcast_ref::<ListArray>() {
                    let v = l.values();
                    v.as_any()
                        .downcast_ref::<StringArray>()
                        .map(|s| s.iter().flatten().map(str::to_string).collect())
                        .unwrap_or_default()
                } else {
                    Vec::new()
                };
                out.insert(chunk.entity_path().to_string(), names);
            }
        }
    }
    out
}
