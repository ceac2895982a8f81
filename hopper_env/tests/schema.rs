//! The layout tables that the binding exports (state, path, phases, failure reasons)
//! agree with the code that fills them.

use hopper_env::dynamics::{
    State, PHI, PHID, STATE_DIM, STATE_NAMES, X, XD, XF, XFD, Y, YD, YF, YFD,
};
use hopper_env::sim::{FailureReason, PathRecorder, Phase, PATH_COLUMNS, PATH_DIM};

#[test]
fn state_names_follow_the_indices() {
    let idx = [X, Y, PHI, XF, YF, XD, YD, PHID, XFD, YFD];
    let names = [
        "x", "y", "phi", "x_f", "y_f", "xdot", "ydot", "phidot", "xdot_f", "ydot_f",
    ];
    for (i, n) in idx.iter().zip(names) {
        assert_eq!(STATE_NAMES[*i], n);
    }
    assert_eq!(State::zeros().len(), STATE_DIM);
}

#[test]
fn phase_codes_index_all() {
    for (i, p) in Phase::ALL.iter().enumerate() {
        assert_eq!(p.code() as usize, i);
    }
    assert_eq!(Phase::ALL.map(Phase::name), ["descent", "stance", "ascent"]);
}

#[test]
fn failure_reasons_are_distinct() {
    let names = FailureReason::ALL.map(|r| r.as_str());
    assert_eq!(
        names,
        ["fall", "slip", "bottom_out", "non_finite", "integrator"]
    );
}

#[test]
fn path_rows_follow_the_columns() {
    assert_eq!(PATH_COLUMNS.len(), PATH_DIM);
    assert_eq!(PATH_COLUMNS[0], "t");
    assert_eq!(&PATH_COLUMNS[1..=STATE_DIM], &STATE_NAMES);
    assert_eq!(PATH_COLUMNS[PATH_DIM - 1], "phase");
    let mut s = State::zeros();
    s[Y] = 0.7;
    s[YFD] = -1.5;
    let rec = PathRecorder {
        points: vec![(0.25, s, Phase::Descent), (0.5, s, Phase::Ascent)],
    };
    let rows = rec.rows();
    assert_eq!(rows.len(), 2 * PATH_DIM);
    let col = |name: &str| PATH_COLUMNS.iter().position(|c| *c == name).unwrap();
    assert_eq!(rows[col("t")], 0.25);
    assert_eq!(rows[col("y")], 0.7);
    assert_eq!(rows[col("ydot_f")], -1.5);
    assert_eq!(rows[col("phase")], 0.0);
    assert_eq!(
        rows[PATH_DIM + col("phase")],
        f64::from(Phase::Ascent.code())
    );
}
