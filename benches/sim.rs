//! Criterion benchmarks of the simulator: rendering one 1280x720 frame of each built-in
//! scene, the MAVLink camera's 4000x2250 still of the portrait scene (drawn, and drawn
//! and encoded as the emulator's camera does), the oracle, and one simulated second of
//! a headless flight (30 rendered frames, each through the vision pipeline in line, as
//! headless runs do).

use criterion::{criterion_group, criterion_main, Criterion};
use skyframe::compose::Style;
use skyframe::drone::{Image, Stick};
use skyframe::link::Link;
use skyframe::sim::camera::Camera;
use skyframe::sim::link::{SimLink, SimOptions};
use skyframe::sim::oracle;
use skyframe::sim::render::Renderer;
use skyframe::sim::scene::{Scene, BUILTIN};
use skyframe::sim::world::World;
use skyframe::vision::{Pipeline, PipelineConfig};
use std::hint::black_box;

fn render(c: &mut Criterion) {
    let r = Renderer::new().unwrap();
    let mut g = c.benchmark_group("render-1280x720");
    for (name, _) in BUILTIN {
        let scene = Scene::builtin(name).unwrap().unwrap();
        let cam = Camera::new(&scene.camera, scene.start);
        let world = World::at(&scene, 0.0);
        let mut img = Image::new(cam.width, cam.height);
        g.bench_function(name, |b| {
            b.iter(|| r.render(&cam, &world, black_box(&mut img)))
        });
    }
    g.finish();
}

fn still(c: &mut Criterion) {
    use skyframe::sim::emulate::mavlink::camera::still::develop;
    let mut g = c.benchmark_group("still-4000x2250");
    g.sample_size(10);
    let scene = Scene::builtin("portrait").unwrap().unwrap();
    let mut link = SimLink::new(scene, SimOptions::default()).unwrap();
    link.takeoff().unwrap();
    link.advance(3.0).unwrap();
    let still = link.still(4000, 2250).unwrap();
    g.bench_function("render", |b| b.iter(|| black_box(still.draw())));
    g.bench_function("render-and-jpeg", |b| {
        b.iter(|| black_box(develop(&still).unwrap()))
    });
    g.finish();
}

fn oracle_and_headless(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    let scene = Scene::builtin("landscape").unwrap().unwrap();
    let style = Style::default();
    g.bench_function("oracle-landscape", |b| {
        b.iter(|| black_box(oracle::search(&scene, &style)))
    });

    let portrait = Scene::builtin("portrait").unwrap().unwrap();
    let mut link = SimLink::new(portrait, SimOptions::default()).unwrap();
    link.takeoff().unwrap();
    link.advance(3.0).unwrap();
    let mut pipeline = Pipeline::new(PipelineConfig {
        background: false,
        ..PipelineConfig::default()
    })
    .unwrap();
    g.bench_function("one-simulated-second-30fps-with-vision", |b| {
        b.iter(|| {
            link.send(Stick {
                yaw: 0.1,
                ..Stick::HOVER
            })
            .unwrap();
            for _ in 0..30 {
                link.advance(1.0 / 30.0).unwrap();
                if let Some(f) = link.frame() {
                    black_box(
                        pipeline
                            .process(&skyframe::vision::mat::to_mat(f.image.get()).unwrap())
                            .unwrap(),
                    );
                }
            }
        })
    });
    g.finish();
}

criterion_group!(benches, render, still, oracle_and_headless);
criterion_main!(benches);
