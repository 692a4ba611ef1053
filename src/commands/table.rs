//! Plain-text tables for the terminal: each column as wide as its widest cell, numbers
//! to the right, the last column left free to run on.

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    /// Text, flush left.
    Left,
    /// Numbers, flush right.
    Right,
}

/// A table being built: a header row, then rows of the same number of cells.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    columns: Vec<(String, Align)>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers.
    pub fn new(columns: &[(&str, Align)]) -> Table {
        Table {
            columns: columns.iter().map(|(h, a)| (h.to_string(), *a)).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row; missing cells are blank, extra ones are joined into the last.
    pub fn row(&mut self, cells: Vec<String>) {
        let n = self.columns.len();
        let mut cells = cells;
        if cells.len() > n {
            let rest = cells.split_off(n - 1).join(" ");
            cells.push(rest);
        }
        cells.resize(n, String::new());
        self.rows.push(cells);
    }

    /// The table as text, two spaces between columns, no trailing spaces.
    pub fn render(&self) -> String {
        let n = self.columns.len();
        let width = |i: usize| {
            self.rows
                .iter()
                .map(|r| r[i].chars().count())
                .chain([self.columns[i].0.chars().count()])
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..n).map(width).collect();
        let header: Vec<String> = self.columns.iter().map(|c| c.0.clone()).collect();
        let mut out = String::new();
        for cells in std::iter::once(&header).chain(&self.rows) {
            let mut line = String::new();
            for (i, cell) in cells.iter().enumerate() {
                if i > 0 {
                    line.push_str("  ");
                }
                let last = i + 1 == n;
                match self.columns[i].1 {
                    Align::Right => line.push_str(&format!("{cell:>w$}", w = widths[i])),
                    Align::Left if last => line.push_str(cell),
                    Align::Left => line.push_str(&format!("{cell:<w$}", w = widths[i])),
                }
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out.trim_end().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_is_as_wide_as_its_widest_cell() {
        let mut t = Table::new(&[
            ("profile", Align::Left),
            ("n", Align::Right),
            ("description", Align::Left),
        ]);
        t.row(vec!["sim".into(), "1".into(), "the simulator".into()]);
        t.row(vec![
            "mavlink-ardupilot".into(),
            "12".into(),
            "ArduPilot".into(),
        ]);
        let text = t.render();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "profile             n  description");
        assert_eq!(lines[1], "sim                 1  the simulator");
        assert_eq!(lines[2], "mavlink-ardupilot  12  ArduPilot");
    }

    #[test]
    fn a_short_row_is_padded_and_a_long_one_joined_into_the_last_column() {
        let mut t = Table::new(&[("a", Align::Left), ("b", Align::Left)]);
        t.row(vec!["x".into()]);
        t.row(vec!["y".into(), "one".into(), "two".into()]);
        assert_eq!(t.render(), "a  b\nx\ny  one two");
    }
}
