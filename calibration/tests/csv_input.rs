//! The CSV inputs: what parses, and errors that name the line.
#![allow(clippy::unwrap_used)]

use calibration::csv_input::{read_pairs_csv, read_points_csv, CsvInputError};

#[test]
fn points_are_split_by_camera_with_their_lines() {
    let text = "camera,x_mm,y_mm,z_mm,i_px,j_px\n\
                left,1,2000,0,320.5,400\n\
                # a comment line\n\
                right, 2 ,2100,10,300,410.25\n\
                \n\
                LEFT,3,2200,20,330,420\n";
    let p = read_points_csv(text.as_bytes()).unwrap();
    assert_eq!(p.left.len(), 2);
    assert_eq!(p.right.len(), 1);
    assert_eq!(p.left_lines, vec![2, 6]);
    assert_eq!(p.right_lines, vec![4]);
    assert_eq!(p.right[0].world_mm.x, 2.0);
    assert_eq!(p.right[0].pixel, (300.0, 410.25));
}

#[test]
fn columns_may_come_in_any_order() {
    let text = "i_px,j_px,camera,x_mm,y_mm,z_mm\n100,200,left,1,2,3\n";
    let p = read_points_csv(text.as_bytes()).unwrap();
    assert_eq!(p.left[0].pixel, (100.0, 200.0));
    assert_eq!(p.left[0].world_mm.z, 3.0);
}

/// Recognises the expected error.
type Check = Box<dyn Fn(&CsvInputError) -> bool>;

#[test]
fn bad_points_files_name_the_line_and_problem() {
    let header = "camera,x_mm,y_mm,z_mm,i_px,j_px\n";
    let cases: Vec<(String, Check)> = vec![
        (
            format!("{header}left,1,2,3,4,5\ncentre,1,2,3,4,5\n"),
            Box::new(
                |e| matches!(e, CsvInputError::UnknownCamera { line: 3, name } if name == "centre"),
            ),
        ),
        (
            format!("{header}left,1,2,3,4,5\nleft,1,2,3,4\n"),
            Box::new(|e| matches!(e, CsvInputError::Malformed { line: 3, .. })),
        ),
        (
            format!("{header}left,1,2,x,4,5\n"),
            Box::new(|e| {
                matches!(
                    e,
                    CsvInputError::NotANumber {
                        line: 2,
                        column: "z_mm",
                        ..
                    }
                )
            }),
        ),
        (
            format!("{header}left,1,2,3,NaN,5\n"),
            Box::new(|e| {
                matches!(
                    e,
                    CsvInputError::NonFinite {
                        line: 2,
                        column: "i_px",
                        ..
                    }
                )
            }),
        ),
        (
            format!("{header}left,1,2,3,4,inf\n"),
            Box::new(|e| {
                matches!(
                    e,
                    CsvInputError::NonFinite {
                        line: 2,
                        column: "j_px",
                        ..
                    }
                )
            }),
        ),
        (
            "camera,x_mm,y_mm,i_px,j_px\nleft,1,2,3,4\n".to_owned(),
            Box::new(
                |e| matches!(e, CsvInputError::Header { line: 1, problem, .. } if problem.contains("z_mm")),
            ),
        ),
        (
            "camera,x_mm,y_mm,z_mm,i_px,j_px,extra\n".to_owned(),
            Box::new(
                |e| matches!(e, CsvInputError::Header { problem, .. } if problem.contains("extra")),
            ),
        ),
        (
            header.to_owned(),
            Box::new(|e| matches!(e, CsvInputError::Empty)),
        ),
        (
            "".to_owned(),
            Box::new(|e| matches!(e, CsvInputError::Header { .. })),
        ),
        (
            format!("{header}left,1,2,3,4,5\n\n# note\nright,1,2,3,4,5,6\n"),
            Box::new(|e| matches!(e, CsvInputError::Malformed { line: 5, .. })),
        ),
        (
            format!("{header}left,1,2,3,4,5\nleft,1,2,3,Ⅳ,5\n"),
            Box::new(|e| matches!(e, CsvInputError::NotANumber { line: 3, .. })),
        ),
    ];
    for (text, check) in cases {
        let err = read_points_csv(text.as_bytes()).unwrap_err();
        assert!(check(&err), "{text:?} gave {err:?}");
        let msg = err.to_string();
        if let CsvInputError::Malformed { line, .. }
        | CsvInputError::UnknownCamera { line, .. }
        | CsvInputError::NonFinite { line, .. } = &err
        {
            assert!(msg.contains(&format!("line {line}")), "{msg}");
        }
    }
}

#[test]
fn pairs_parse_and_bad_ones_name_the_line() {
    let p = read_pairs_csv("il,jl,ir,jr\n1,2,3,4\n5.5,6,7,8\n".as_bytes()).unwrap();
    assert_eq!(p.len(), 2);
    assert_eq!(p[1].left_px, (5.5, 6.0));
    assert_eq!(p[1].right_px, (7.0, 8.0));
    assert_eq!(p[1].line, 3);
    assert!(read_pairs_csv("il,jl,ir,jr\n".as_bytes())
        .unwrap()
        .is_empty());
    let err = read_pairs_csv("il,jl,ir,jr\n1,2,3,4\n1,2,three,4\n".as_bytes()).unwrap_err();
    assert!(matches!(
        err,
        CsvInputError::NotANumber {
            line: 3,
            column: "ir",
            ..
        }
    ));
    assert!(err.to_string().starts_with("line 3"), "{err}");
    let err = read_pairs_csv("il,jl,ir\n1,2,3\n".as_bytes()).unwrap_err();
    assert!(matches!(err, CsvInputError::Header { .. }));
}

/// Issue 18: `calibrate cameras` accepted points 10¹² mm away. A point beyond 100 m, or a
/// pixel beyond any sensor, is refused naming the line and column.
#[test]
fn implausibly_far_points_and_pixels_are_refused() {
    let header = "camera,x_mm,y_mm,z_mm,i_px,j_px\n";
    let ok = "left,1,2000,0,320,240\n";
    assert!(read_points_csv(format!("{header}{ok}left,100000,0,0,1,1\n").as_bytes()).is_ok());
    for (row, column) in [
        ("left,1,1e12,0,320,240", "y_mm"),
        ("right,-100001,2000,0,320,240", "x_mm"),
        ("left,1,2000,1e300,320,240", "z_mm"),
        ("left,1,2000,0,1e300,240", "i_px"),
        ("right,1,2000,0,320,-2e5", "j_px"),
    ] {
        let err = read_points_csv(format!("{header}{ok}{row}\n").as_bytes()).unwrap_err();
        assert!(
            matches!(err, CsvInputError::OutOfRange { line: 3, column: c, .. } if c == column),
            "{row}: {err:?}"
        );
        let msg = err.to_string();
        assert!(msg.contains("line 3") && msg.contains(column), "{msg}");
    }
}
