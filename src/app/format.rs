//! Numbers on screen: four significant digits (a projector shows a few digits, not the
//! seventeen of an f64), the full value in the hover text and on the clipboard.

/// `x` with four significant digits: fixed notation between 1e-3 and 1e5, scientific outside
/// (`2.331e-15`, `1.162e+03` → `1162`), `−` for negative numbers.
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    let text = if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let t = format!("{a:.decimals$}");
        // 1.500 → 1.5, 2.000 → 2
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        let t = format!("{a:.3e}");
        match t.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => t,
        }
    };
    if x < 0.0 { format!("−{text}") } else { text }
}

/// An optional number: `—` when absent.
pub fn short_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), short)
}

/// A duration for people: `85 ms`, `1.3 s`, `2 min 5 s`.
pub fn seconds(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        "—".into()
    } else if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else if s < 60.0 {
        format!("{s:.1} s")
    } else {
        format!("{} min {:.0} s", (s / 60.0).floor(), s % 60.0)
    }
}

/// The full value, as Rust prints an f64 (round-trips exactly).
pub fn full(x: f64) -> String {
    format!("{x}")
}

/// A number shown with four digits; hovering shows every digit, clicking copies them.
pub fn number_ui(ui: &mut egui::Ui, x: f64) -> egui::Response {
    let r = ui
        .add(egui::Label::new(short(x)).sense(egui::Sense::click()))
        .on_hover_text(format!("{} (click to copy)", full(x)));
    if r.clicked() {
        ui.ctx().copy_text(full(x));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_fixed_in_range_scientific_outside() {
        assert_eq!(short(0.0000000000000023314683517128287), "2.331e-15");
        assert_eq!(short(0.13040917), "0.1304");
        assert_eq!(short(1.5), "1.5");
        assert_eq!(short(2.0), "2");
        assert_eq!(short(1163.51), "1164");
        assert_eq!(short(-2.8119), "−2.812");
        assert_eq!(short(3374210.0), "3.374e6");
        assert_eq!(short(f64::NAN), "—");
        assert_eq!(full(0.1 + 0.2), "0.30000000000000004");
    }
}
