mod common;
use lucent_pathtrace::{PathTraceSettings, PathTracer};
use lucent_render::view::{Camera, Environment};
use lucent_render::GpuScene;
use lucent_scene::builder::ModelBuilder;
use lucent_scene::{Scene, Trs};

fn extent(p: &[[f32; 3]], t: &[u32]) -> f32 {
    let mut e = 0f32;
    for j in 0..3 {
        let v = t.iter().map(|&i| p[i as usize][j]);
        let lo = v.clone().fold(f32::MAX, f32::min);
        let hi = v.fold(f32::MIN, f32::max);
        e = e.max(hi - lo);
    }
    e
}

fn morton(p: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> u64 {
    let mut code = 0u64;
    let q: Vec<u64> = (0..3)
        .map(|j| (((p[j] - lo[j]) / (hi[j] - lo[j]).max(1e-9)).clamp(0.0, 1.0) * 1023.0) as u64)
        .collect();
    for bit in (0..10).rev() {
        for j in 0..3 {
            code = (code << 1) | ((q[j] >> bit) & 1);
        }
    }
    code
}

fn body(mode: &str, limit: f32) -> Scene {
    let corpus = lucent_testdata::corpus().unwrap();
    let name = if mode.starts_with("h") {
        "DamagedHelmet"
    } else {
        "ToyCar"
    };
    let model = lucent_scene::load(&corpus.model(name).path, &Default::default()).unwrap();
    let g = lucent_scene::geometry::decode(&model, 0, 0, None).unwrap();
    let mut positions = g.positions.clone();
    let mut normals = g.normals.clone();
    let mut uvs = g.uv0.clone();
    let mut indices = Vec::new();
    let mut stack: Vec<[u32; 3]> = g
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    while let Some(t) = stack.pop() {
        let e = extent(&positions, &t);
        if e <= limit || mode != "split" && mode != "drop" {
            indices.extend(t);
            continue;
        }
        if mode == "drop" {
            continue;
        }
        // split the longest edge
        let len = |a: u32, b: u32| {
            let (a, b) = (positions[a as usize], positions[b as usize]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let edges = [(0, 1, 2), (1, 2, 0), (2, 0, 1)];
        let &(a, b, c) = edges
            .iter()
            .max_by(|x, y| len(t[x.0], t[x.1]).total_cmp(&len(t[y.0], t[y.1])))
            .unwrap();
        let (ia, ib) = (t[a] as usize, t[b] as usize);
        let mid = |u: [f32; 3], v: [f32; 3]| {
            [
                (u[0] + v[0]) / 2.0,
                (u[1] + v[1]) / 2.0,
                (u[2] + v[2]) / 2.0,
            ]
        };
        positions.push(mid(positions[ia], positions[ib]));
        normals.push(mid(normals[ia], normals[ib]));
        uvs.push([
            (uvs[ia][0] + uvs[ib][0]) / 2.0,
            (uvs[ia][1] + uvs[ib][1]) / 2.0,
        ]);
        let m = (positions.len() - 1) as u32;
        let mut t1 = t;
        t1[b] = m;
        let mut t2 = t;
        t2[a] = m;
        let _ = c;
        stack.push(t1);
        stack.push(t2);
    }
    if mode == "sub" {
        indices.truncate(limit as usize * 3);
    }
    if mode == "stride" {
        let k = limit as usize;
        indices = indices
            .chunks_exact(3)
            .enumerate()
            .filter(|(i, _)| i % k == 0)
            .flat_map(|(_, t)| t.to_vec())
            .collect();
    }
    if mode.ends_with("shuffle") {
        let mut tris: Vec<[u32; 3]> = indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let mut rng = 0x12345678u64;
        for i in (1..tris.len()).rev() {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = (rng >> 33) as usize % (i + 1);
            tris.swap(i, j);
        }
        indices = tris.concat();
    }
    if mode.ends_with("morton") {
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for p in &positions {
            for j in 0..3 {
                lo[j] = lo[j].min(p[j]);
                hi[j] = hi[j].max(p[j]);
            }
        }
        let mut tris: Vec<(u64, [u32; 3])> = indices
            .chunks_exact(3)
            .map(|t| {
                let c: [f32; 3] = std::array::from_fn(|j| {
                    (positions[t[0] as usize][j]
                        + positions[t[1] as usize][j]
                        + positions[t[2] as usize][j])
                        / 3.0
                });
                (morton(c, lo, hi), [t[0], t[1], t[2]])
            })
            .collect();
        tris.sort_by_key(|t| t.0);
        indices = tris.iter().flat_map(|t| t.1).collect();
    }
    eprintln!("{mode} {limit}: {} triangles", indices.len() / 3);
    let mut b = ModelBuilder::new();
    let mat = b.add_material("m", [0.8, 0.8, 0.8, 1.0], 0.0, 0.5);
    let mut prims = Vec::new();
    if mode == "two" {
        let half = indices.len() / 6 * 3;
        let g1 = b.add_geometry(
            &positions,
            Some(&normals),
            Some(&uvs),
            Some(&indices[..half]),
        );
        let g2 = b.add_geometry(
            &positions,
            Some(&normals),
            Some(&uvs),
            Some(&indices[half..]),
        );
        prims.push((g1, Some(mat)));
        prims.push((g2, Some(mat)));
    } else {
        let geo = b.add_geometry(&positions, Some(&normals), Some(&uvs), Some(&indices));
        prims.push((geo, Some(mat)));
    }
    let mesh = b.add_mesh("body", &prims);
    let node = b.add_node("body", Some(mesh), Trs::default());
    b.add_scene("s", &[node]);
    Scene::new(b.build()).unwrap()
}

#[test]
fn scratch() {
    let ctx = common::context();
    let which = std::env::var("WHICH").unwrap_or_default();
    let mut pt: Option<PathTracer> = None;
    for item in which.split(',') {
        let (mode, limit) = item.split_once(':').unwrap_or((item, "1e9"));
        let mut scene = if mode == "helmet" || mode == "car" {
            let corpus = lucent_testdata::corpus().unwrap();
            let name = if mode == "helmet" {
                "DamagedHelmet"
            } else {
                "ToyCar"
            };
            Scene::load(&corpus.model(name).path, &Default::default()).unwrap()
        } else {
            body(mode, limit.parse().unwrap())
        };
        let camera = Camera::framing(&scene, 1.0);
        let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        let p = pt.get_or_insert_with(|| PathTracer::new(&ctx, &gpu).unwrap());
        let s = PathTraceSettings {
            width: 48,
            height: 48,
            camera,
            environment: Environment::Sky,
            spp: 1,
            max_bounces: 0,
            ..Default::default()
        };
        for _ in 0..2 {
            let f = p.render(&ctx, &gpu, &scene, &s, &mut |_, _| {}).unwrap();
            common::dump(&f, item);
        }
        eprintln!("RESULT {item}: {:.0}", p.last_stats().samples_per_second);
        gpu.destroy(&ctx);
    }
    if let Some(p) = pt {
        p.destroy(&ctx);
    }
    common::finish(ctx);
}
