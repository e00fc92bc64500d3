use firehair::hair::HairSimulation;
use firehair::hair::parameters::Motion;
use firehair::scene::Scene;
fn main() {
    let mut scene = Scene::builtin();
    let args: Vec<String> = std::env::args().collect();
    scene.hair.substeps = args[1].parse().unwrap();
    scene.character.motion = Motion::Still;
    let mut sim = HairSimulation::new(&scene).unwrap();
    let f0 = sim.frame();
    let t = std::time::Instant::now();
    for k in 1..=24 { let f = sim.advance_to(k as f32 / 24.0).unwrap();
      let d = f.strands.iter().zip(&f0.strands).map(|(a,b)| a.points.last().unwrap().distance(*b.points.last().unwrap())).fold(0.0f32, f32::max);
      if k % 6 == 0 { println!("frame {k} max tip displacement {d}"); } }
    println!("{:?}", t.elapsed());
}
