//! Criterion benchmarks of the per-frame work: the vision pipeline as shipped, the naive
//! baseline, the line stage alone, and the scorer. `skyframe bench vision` reports the
//! end-to-end figures (throughput, percentiles, recall); these isolate the stages.

use criterion::{criterion_group, criterion_main, Criterion};
use skyframe::bench::vision::footage;
use skyframe::compose::{score, Style};
use skyframe::vision::lines::{self, LineParams};
use skyframe::vision::pipeline::to_gray;
use skyframe::vision::{Pipeline, PipelineConfig};
use std::hint::black_box;

fn vision(c: &mut Criterion) {
    let frames = footage(100, 1).expect("synthetic footage");
    let mut g = c.benchmark_group("vision-1280x720");
    g.sample_size(30);

    let mut shipped = Pipeline::new(PipelineConfig::default()).expect("cascade");
    let mut i = 0;
    g.bench_function("pipeline-process", |b| {
        b.iter(|| {
            let o = shipped.process(&frames[i % frames.len()].image).unwrap();
            i += 1;
            black_box(o)
        })
    });

    let mut naive = Pipeline::new(PipelineConfig {
        background: false,
        faces: skyframe::vision::faces::FaceParams {
            detect_scale: 0.5,
            ..Default::default()
        },
        ..PipelineConfig::default()
    })
    .expect("cascade");
    let mut j = 0;
    g.bench_function("naive-full-cascade-half-res", |b| {
        b.iter(|| {
            let o = naive.still(&frames[j % frames.len()].image).unwrap();
            j += 1;
            black_box(o)
        })
    });

    let gray = to_gray(&frames[0].image).unwrap();
    g.bench_function("lines-detect-and-merge", |b| {
        b.iter(|| black_box(lines::detect(&gray, &LineParams::default()).unwrap()))
    });

    let layout = naive.still(&frames[0].image).unwrap().layout();
    let style = Style::default();
    g.bench_function("score", |b| b.iter(|| black_box(score(&layout, &style))));
    g.finish();
}

criterion_group!(benches, vision);
criterion_main!(benches);
