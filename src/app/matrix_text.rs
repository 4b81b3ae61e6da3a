//! Matrices as text: read what people paste (MATLAB `[-2 1; 0 0.8]`, NumPy / JSON
//! `[[-2, 1], [0, 0.8]]`, `np.array(...)`, a bare number) and write them back in the same
//! forms. Pure string handling; no numerics.

use sporadic_core::scenario::Rows;

/// Parses a matrix; the error says what is wrong where.
pub fn parse_matrix(text: &str) -> Result<Rows, String> {
    let mut t = text.trim();
    for prefix in ["np.array(", "numpy.array(", "array("] {
        if let Some(rest) = t.strip_prefix(prefix) {
            t = rest
                .strip_suffix(')')
                .ok_or("missing ')' after np.array(")?
                .trim();
        }
    }
    if t.is_empty() {
        return Err("empty: write e.g. [1 2; 3 4] or [[1, 2], [3, 4]]".into());
    }
    let rows =
        if t.starts_with("[[") || (t.starts_with('[') && t[1..].trim_start().starts_with('[')) {
            parse_nested(t)?
        } else {
            parse_matlab(t)?
        };
    let cols = rows.first().map_or(0, Vec::len);
    if rows.is_empty() || cols == 0 {
        return Err("no entries".into());
    }
    if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != cols) {
        return Err(format!(
            "row {} has {} entries, row 1 has {cols}",
            i + 1,
            r.len()
        ));
    }
    Ok(rows)
}

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", s.trim()))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{}' is not finite", s.trim()))
    }
}

/// `[a b; c d]`, brackets optional, rows by `;` or new lines, entries by spaces or commas.
fn parse_matlab(t: &str) -> Result<Rows, String> {
    let inner = match t.strip_prefix('[') {
        Some(rest) => match rest.rfind(']') {
            Some(end) if !rest[end + 1..].trim().is_empty() => {
                return Err(format!("unexpected '{}' after ']'", rest[end + 1..].trim()));
            }
            Some(end) => &rest[..end],
            None => return Err("missing ']' at the end".into()),
        },
        None => t,
    };
    if inner.contains('[') || inner.contains(']') {
        return Err("unbalanced brackets".into());
    }
    inner
        .split([';', '\n'])
        .map(str::trim)
        .filter(|r| !r.is_empty())
        .map(|r| {
            r.split([' ', ',', '\t'])
                .filter(|x| !x.is_empty())
                .map(number)
                .collect()
        })
        .collect()
}

/// `[[a, b], [c, d]]` (also `[[a b] [c d]]`).
fn parse_nested(t: &str) -> Result<Rows, String> {
    let inner = t
        .strip_prefix('[')
        .and_then(|r| r.strip_suffix(']'))
        .ok_or("unbalanced brackets")?;
    let mut rows = Vec::new();
    let mut rest = inner.trim();
    while !rest.is_empty() {
        let start = rest.find('[').ok_or("expected '[' to start a row")?;
        if !rest[..start].trim().trim_matches(',').trim().is_empty() {
            return Err(format!(
                "unexpected '{}' between rows",
                rest[..start].trim()
            ));
        }
        let end = rest[start..].find(']').ok_or("unbalanced brackets")? + start;
        let row = &rest[start + 1..end];
        if row.contains('[') {
            return Err("more than two levels of brackets".into());
        }
        rows.push(
            row.split([',', ' ', '\t', '\n'])
                .filter(|x| !x.trim().is_empty())
                .map(number)
                .collect::<Result<Vec<f64>, String>>()?,
        );
        rest = rest[end + 1..].trim();
    }
    Ok(rows)
}

fn fmt(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

/// `[-2 1; 0 0.8]`
pub fn to_matlab(m: &Rows) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| r.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(" "))
        .collect();
    format!("[{}]", rows.join("; "))
}

/// `np.array([[-2, 1], [0, 0.8]])`
pub fn to_numpy(m: &Rows) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| {
            format!(
                "[{}]",
                r.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(", ")
            )
        })
        .collect();
    format!("np.array([{}])", rows.join(", "))
}

/// A vector (initial state) as `[a, b]`.
pub fn parse_vector(text: &str) -> Result<Vec<f64>, String> {
    let rows = parse_matrix(text)?;
    if rows.len() == 1 {
        Ok(rows[0].clone())
    } else if rows.iter().all(|r| r.len() == 1) {
        Ok(rows.iter().map(|r| r[0]).collect())
    } else {
        Err("expected a vector (one row or one column)".into())
    }
}

pub fn vector_text(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_matlab_numpy_json_and_scalars() {
        let want = vec![vec![-2.0, 1.0], vec![0.0, 0.8]];
        for text in [
            "[-2 1; 0 0.8]",
            "-2 1; 0 0.8",
            "[-2, 1; 0, 0.8]",
            "[[-2, 1], [0, 0.8]]",
            "np.array([[-2, 1], [0, 0.8]])",
            "[-2 1\n 0 0.8]",
            "[[-2 1] [0 0.8]]",
        ] {
            assert_eq!(parse_matrix(text).as_ref(), Ok(&want), "{text}");
        }
        assert_eq!(parse_matrix("5"), Ok(vec![vec![5.0]]));
        assert_eq!(parse_matrix("[0.1 0]"), Ok(vec![vec![0.1, 0.0]]));
        assert_eq!(parse_matrix("[[1], [2]]"), Ok(vec![vec![1.0], vec![2.0]]));
    }

    #[test]
    fn says_what_is_wrong() {
        assert_eq!(
            parse_matrix("[1 2; 3]"),
            Err("row 2 has 1 entries, row 1 has 2".into())
        );
        assert_eq!(parse_matrix("[1 x]"), Err("'x' is not a number".into()));
        assert!(parse_matrix("[[1, 2], [3, 4]").is_err());
        assert!(parse_matrix("").is_err());
        assert_eq!(parse_matrix("[1 inf]"), Err("'inf' is not finite".into()));
        assert_eq!(
            parse_matrix("[-2 1; 0 0.8] x"),
            Err("unexpected 'x' after ']'".into())
        );
        assert_eq!(
            parse_matrix("[1 2; 3 4"),
            Err("missing ']' at the end".into())
        );
    }

    #[test]
    fn writes_back_what_it_reads() {
        let m = vec![vec![-2.0, 1.0], vec![0.0, 0.8]];
        assert_eq!(to_matlab(&m), "[-2 1; 0 0.8]");
        assert_eq!(parse_matrix(&to_matlab(&m)), Ok(m.clone()));
        assert_eq!(parse_matrix(&to_numpy(&m)), Ok(m));
    }
}
