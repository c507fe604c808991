//! Prints a model's moving joints as a whitespace table, one joint per line, so that another library
//! can rebuild exactly the same tree (used by `benches/reference/pinocchio_bench.cpp` to time
//! Pinocchio on our built-in G1 on the same machine as `cargo bench --bench dynamics`).
//!
//! `cargo run --release --example model_table -- [g1|h1_2] > g1.txt`
//!
//! Columns: joint name, parent joint index, type (`F` free flyer, `X`/`Y`/`Z` revolute about a
//! coordinate axis, `G` revolute about the axis that follows, `P` prismatic), axis x y z, placement
//! rotation (9, row-major) and translation (3), body mass, centre of mass (3), rotational inertia
//! about the centre of mass (xx xy xz yy yz zz), armature of the joint's first dof.

use hafo_dynamics::{Axis, JointType};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() > 1 {
        eprintln!("model_table: one argument at most (usage: model_table [g1|h1_2]); got {args:?}");
        std::process::exit(2);
    }
    let robot = args.first().cloned().unwrap_or_else(|| "g1".into());
    let model = match robot.as_str() {
        "g1" => hafo_robots::g1_29dof().model,
        "h1_2" => hafo_robots::h1_2().model,
        other => {
            eprintln!("model_table: unknown robot '{other}' (usage: model_table [g1|h1_2])");
            std::process::exit(2);
        }
    };
    for (i, j) in model.joints().iter().enumerate().skip(1) {
        let axis = |a: &Axis| match a {
            Axis::X => ("X", [1.0, 0.0, 0.0]),
            Axis::Y => ("Y", [0.0, 1.0, 0.0]),
            Axis::Z => ("Z", [0.0, 0.0, 1.0]),
            Axis::General(u) => ("G", [u.x, u.y, u.z]),
        };
        let (kind, u) = match &j.jtype {
            JointType::FreeFlyer => ("F", [0.0; 3]),
            JointType::Revolute(a) => axis(a),
            JointType::Prismatic(a) => ("P", axis(a).1),
            JointType::Universe => continue,
        };
        let r = &j.placement.rotation;
        let p = &j.placement.translation;
        let b = &model.bodies()[i].inertia;
        let ic = &b.rotational_inertia_at_com;
        let mut values = vec![u[0], u[1], u[2]];
        values.extend((0..9).map(|k| r[(k / 3, k % 3)]));
        values.extend([p.x, p.y, p.z, b.mass, b.com.x, b.com.y, b.com.z]);
        values.extend([
            ic[(0, 0)],
            ic[(0, 1)],
            ic[(0, 2)],
            ic[(1, 1)],
            ic[(1, 2)],
            ic[(2, 2)],
        ]);
        values.push(model.armature()[j.idx_v]);
        let values: Vec<String> = values.iter().map(|x| format!("{x:e}")).collect();
        println!("{} {} {} {}", j.name, j.parent.0, kind, values.join(" "));
    }
}
