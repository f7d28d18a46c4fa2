//! The miniature tree reads back as the published layout: records, splits, attributes, facts
//! without warnings under the default assumptions, and file labels that agree with the
//! annotator's; wrong assumptions show up as warnings and as labels that disagree.

use aeuav_annotate::FitOptions;
use aeuav_dataset::{
    Assumptions, Dataset, FrameBase, MiniatureOptions, TimeOrigin, write_miniature,
};

#[test]
fn the_miniature_tree_reads_back_and_its_labels_check_the_assumptions() {
    let dir = tempfile::tempdir().unwrap();
    let options = MiniatureOptions {
        duration_secs: 1,
        ..MiniatureOptions::default()
    };
    let written = write_miniature(dir.path(), &options).unwrap();
    assert_eq!(written.len(), 4);
    let dataset = Dataset::open(dir.path()).unwrap();
    assert_eq!(dataset.records.len(), 4);
    let names: Vec<&str> = dataset.splits.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["test", "train", "val"]);
    let test = dataset.select(Some("test")).unwrap();
    assert_eq!(test.records.len(), 1);
    assert!(test.missing.is_empty());
    let all = dataset.select(None).unwrap();
    assert_eq!(all.records.len(), 4);
    let error = dataset.select(Some("holdout")).unwrap_err().to_string();
    assert!(
        error.contains("no split \"holdout\"") && error.contains("\"train\""),
        "{error}"
    );

    let assumptions = Assumptions::default();
    for (record, w) in dataset.records.iter().zip(&{
        let mut w = written.clone();
        w.sort_by(|a, b| (&a.flight, &a.name).cmp(&(&b.flight, &b.name)));
        w
    }) {
        assert_eq!(record.name, w.name);
        let name = record.parsed.as_ref().expect("a published-style name");
        assert_eq!(name.frames, (2, 13));
        assert!(record.keyframes.is_some() && record.spline_pickle.is_none());
        assert_eq!(record.splits, [w.split]);
        assert!(!record.description.is_empty() && !record.attributes.is_empty());
        let facts = record.facts(&assumptions).unwrap();
        assert_eq!(facts.events, w.events, "{}", record.name);
        assert_eq!(facts.keyframes, w.keyframes);
        assert_eq!(facts.labels.as_deref(), Some("/CD/labels"));
        assert!(facts.warnings.is_empty(), "{:?}", facts.warnings);
        let (t0, _) = facts.span_micros.unwrap();
        let start = (name.segment_secs.0 * 1e6) as i64;
        assert!(
            (start..start + 1000).contains(&t0),
            "events start at the segment: {t0}"
        );
        let (f0, f1) = facts.keyframe_frames.unwrap();
        assert!(
            (f0 - 2.0).abs() < 0.02 && (f1 - 13.0).abs() < 0.02,
            "{f0} {f1}"
        );
        let agreement = record
            .label_agreement(&assumptions, &FitOptions::default())
            .unwrap()
            .expect("labels");
        assert_eq!(agreement.events + agreement.outside_span, w.events);
        assert_eq!(
            agreement.file_target + agreement.file_target_outside_span,
            w.target_events
        );
        assert!(
            agreement.iou().is_some_and(|iou| iou > 0.8),
            "{} {agreement:?}",
            record.name
        );

        // Frame 0 at the clock's zero: keyframes before the events, labels that miss.
        let wrong = Assumptions {
            time_origin: TimeOrigin::Micros(0),
            ..Assumptions::default()
        };
        let facts = record.facts(&wrong).unwrap();
        assert!(
            facts.warnings.iter().any(|w| w.contains("--time-origin")),
            "{:?}",
            facts.warnings
        );
        let agreement = record
            .label_agreement(&wrong, &FitOptions::default())
            .unwrap()
            .unwrap();
        assert_eq!((agreement.both, agreement.iou()), (0, None));
        // The segment start is the same origin, give or take the first event's delay.
        let segment = Assumptions {
            time_origin: TimeOrigin::SegmentStart,
            ..Assumptions::default()
        };
        assert!(record.facts(&segment).unwrap().warnings.is_empty());
        // Frames counted from the annotated start: past the name's range.
        let shifted = Assumptions {
            frame_base: FrameBase::Annotated,
            ..Assumptions::default()
        };
        let facts = record.facts(&shifted).unwrap();
        assert!(
            facts
                .warnings
                .iter()
                .any(|w| w.contains("outside the name's")),
            "{:?}",
            facts.warnings
        );
    }
}
