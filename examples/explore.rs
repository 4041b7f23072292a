use lensmold::pipeline::check::setup;
use lensmold::spec::Spec;
use lensmold::tolerance::deviation::LensDeviation;
use lensmold::tolerance::evaluate::{LensKind, AXES, AXIS_NAMES};
fn main() {
    let spec = Spec::default_spec();
    let (ctx, plan) = setup(&spec).unwrap();
    let nom = LensDeviation::nominal(ctx.poisson);
    for kind in [LensKind::Interior, LensKind::EdgeOuter] {
        for kt in [0.0125, 0.085] {
            let m0 = ctx.model(kind, &nom, kt).unwrap();
            let t0 = ctx.traced(kind, &nom, kt).unwrap().0;
            println!(
                "{kind:?} kt {kt}: model [{:.4} {:.4}] traced [{:.4} {:.4}] (deg)",
                m0.lo.to_degrees(),
                m0.hi.to_degrees(),
                t0.lo.to_degrees(),
                t0.hi.to_degrees()
            );
            let place = if kind == LensKind::Interior { plan.sites[0].places[0] } else { plan.sites[1].places[0] };
            let _ = place;
            for a in 0..AXES {
                let mut u = [0.0; AXES];
                u[a] = if a == 5 { -1.0 } else { 1.0 };
                let half = [0.04, 0.04, 0.3, 0.02, 0.005, 0.01, 0.05, 0.005];
                let mut d = nom;
                match a {
                    0 => d.form.depth = half[0],
                    1 => d.form.radius = half[1],
                    2 => d.offset_along = half[2],
                    3 => d.d_hole = half[3],
                    4 => d.d_eta = half[4],
                    5 => d.poisson = 0.48,
                    6 => d.d_sheet = half[6],
                    _ => d.scale = 1.0 - half[7],
                }
                let m = ctx.model(kind, &d, kt).unwrap();
                let t = ctx.traced(kind, &d, kt).unwrap().0;
                let des = 7.0 * kt / 23.0;
                println!(
                    "  {:8}: model dlo {:+.4} dhi {:+.4}  traced dlo {:+.4} dhi {:+.4}  (FOV_des units)",
                    AXIS_NAMES[a],
                    (m.lo - m0.lo) / des,
                    (m.hi - m0.hi) / des,
                    (t.lo - t0.lo) / des,
                    (t.hi - t0.hi) / des
                );
            }
        }
    }
}
