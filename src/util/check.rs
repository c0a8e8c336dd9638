//! Checks of a single value that every parser shares: the message says what the value must be
//! and what it was; the caller adds the file, line and field.

/// Positive and finite, or why not.
pub(crate) fn positive(v: f64) -> std::result::Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("must be finite and > 0, got {v}"))
    }
}

/// Non-negative and finite, or why not.
pub(crate) fn non_negative(v: f64) -> std::result::Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("must be finite and ≥ 0, got {v}"))
    }
}
