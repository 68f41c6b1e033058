//! `glint info`.

use anyhow::Result;
use clap::Args;
use glint::scene::{BuildOptions, Scene};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct InfoArgs {
    /// Scene file (pbrt-v4 format).
    pub scene: PathBuf,
    /// Acceleration structure to build and describe.
    #[arg(long, value_enum, default_value = "bvh")]
    pub accel: crate::render::AccelArg,
}

pub fn run(a: InfoArgs) -> Result<ExitCode> {
    let loaded = crate::render::load(&a.scene, true)?;
    let d = &loaded.desc;
    let opts = BuildOptions {
        accel: a.accel.kind(),
        ..BuildOptions::default()
    };
    let (scene, warnings) = Scene::build(d, &opts).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in &warnings {
        eprintln!("{w}");
    }
    println!("scene:       {}", a.scene.display());
    println!(
        "film:        {}x{} -> {}",
        d.film.x_resolution, d.film.y_resolution, d.film.filename
    );
    println!(
        "camera:      {:?}, lens radius {}, focal distance {}",
        d.camera.kind, d.camera.lens_radius, d.camera.focal_distance
    );
    println!(
        "sampler:     {:?}, {} spp",
        d.sampler.kind,
        scene.sampler.samples_per_pixel()
    );
    println!(
        "filter:      {:?}, radius {} x {}",
        d.filter.kind, d.filter.radius.x, d.filter.radius.y
    );
    println!(
        "integrator:  {}, maxdepth {}",
        d.integrator.name, d.integrator.max_depth
    );
    println!(
        "shapes:      {} ({} meshes with {} triangles, {} bilinear meshes with {} patches, {} spheres, {} disks, {} cylinders)",
        d.shapes.len(),
        scene.shapes.meshes.len(),
        scene.triangle_count(),
        scene.shapes.bilinear_meshes.len(),
        scene
            .shapes
            .bilinear_meshes
            .iter()
            .map(|m| m.num_patches())
            .sum::<usize>(),
        scene.shapes.spheres.len(),
        scene.shapes.disks.len(),
        scene.shapes.cylinders.len()
    );
    if !scene.instances.is_empty() {
        let obj_tris: usize = scene.objects.iter().map(|o| o.triangle_count()).sum();
        let inst_tris: usize = scene
            .instances
            .iter()
            .map(|i| scene.objects[i.object as usize].triangle_count())
            .sum();
        let obj_bytes: usize = scene.objects.iter().map(|o| o.memory_bytes()).sum();
        let inst_bytes = scene.instances.len() * std::mem::size_of::<glint::instance::Instance>()
            + scene.instance_accel.info().memory_bytes;
        println!(
            "instances:   {} of {} objects ({} triangles defined, {} drawn); objects {:.1} MiB, instances + top-level BVH {:.1} MiB ({} bytes per instance)",
            scene.instances.len(),
            scene.objects.len(),
            obj_tris,
            inst_tris,
            obj_bytes as f64 / (1 << 20) as f64,
            inst_bytes as f64 / (1 << 20) as f64,
            inst_bytes / scene.instances.len()
        );
    }
    println!("materials:   {}", d.materials.len());
    println!(
        "lights:      {} ({} from area lights)",
        scene.lights.len(),
        scene.lights.len() - d.lights.len()
    );
    let b = scene.bounds;
    println!(
        "bounds:      [{:.4} {:.4} {:.4}] - [{:.4} {:.4} {:.4}]",
        b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
    );
    let i = scene.accel.info();
    let layout = match i.layout {
        Some(glint::accel::Layout::Copies) => ", vertex copies in the leaves",
        Some(glint::accel::Layout::Shared) => ", shared vertices in the leaves",
        None => "",
    };
    println!(
        "accel:       {} nodes ({} leaves, {:.2} primitives per leaf), depth {}, {:.1} KiB, SAH cost {:.1}{layout}",
        i.node_count,
        i.leaf_count,
        i.avg_leaf_size,
        i.max_depth,
        i.memory_bytes as f64 / 1024.0,
        i.sah_cost
    );
    let tris = scene.triangle_count();
    if tris > 0 {
        let mesh_bytes: usize = scene.shapes.meshes.iter().map(|m| m.memory_bytes()).sum();
        let prim_bytes = scene.prims.memory_bytes();
        let total = mesh_bytes + prim_bytes + i.memory_bytes;
        println!(
            "memory:      {:.1} MiB ({:.1} bytes per triangle: mesh {}, primitives {}, BVH {})",
            total as f64 / (1 << 20) as f64,
            total as f64 / tris as f64,
            mesh_bytes,
            prim_bytes,
            i.memory_bytes
        );
    }
    Ok(ExitCode::SUCCESS)
}
