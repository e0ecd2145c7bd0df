//! Kernel benches (one core, faer sequential): element matrices, a modes job and
//! a flutter job for the seed's shell at n = 23 with 20 to 160 elements, on
//! the banded Lanczos path and on the dense oracle.
//!
//! `cargo bench --bench kernel` (divan prints median and mean per benchmark).

use shellflutter::aero::Flow;
use shellflutter::samples::seed_shell;
use shellflutter::shell::{ElementMatrices, EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use shellflutter::solve::flutter::{AeroelasticSystem, FlutterOptions};

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    // As `shellflutter run` does (see `study::allocator`).
    shellflutter::study::allocator::keep_freed_memory();
    divan::main();
}

const N: usize = 23;

fn system(elements: usize) -> StructuralSystem {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, N).unwrap()
}

/// Roots, displacement functions and all six element matrices of one element.
#[divan::bench]
fn element_matrices() -> ElementMatrices {
    let shell = seed_shell();
    ElementMatrices::new(divan::black_box(&shell), N, shell.length / 20.0)
        .unwrap()
        .0
}

/// A whole lone modes job: build and assemble (uniform mesh: one element
/// computed), end conditions, banded shift-invert Lanczos, the ten lowest
/// frequencies.
#[divan::bench(args = [20, 80, 160])]
fn modes_job(elements: usize) -> Vec<f64> {
    system(divan::black_box(elements))
        .lowest_frequencies_hz(Prestress::new(0.5, 0.0), 10)
        .unwrap()
}

/// The modes entry point of `study::analysis` on a lone job (what the Python
/// module's `sf.modes` calls, and the baseline of its overhead in
/// docs/python.md): the seed shell at n = 23, pm = 0.5, on a fixed mesh
/// (0: `elements = "auto"`, mesh_tolerance 1e-4).
#[divan::bench(args = [20, 80, 0])]
fn modes_entry_point(elements: usize) -> Vec<f64> {
    use shellflutter::study::analysis::{Conditions, ShellModel, modes::modes_of};
    use shellflutter::study::spec::MeshChoice;
    let model = ShellModel {
        shell: seed_shell(),
        ends: Ends::both(EndCondition::SimplySupported),
        elements: match elements {
            0 => MeshChoice::Auto {
                tolerance: MeshChoice::DEFAULT_TOLERANCE,
            },
            e => MeshChoice::Elements(e),
        },
        damping: Vec::new(),
    };
    let c = Conditions {
        pm: 0.5,
        ..Conditions::n(N)
    };
    modes_of(divan::black_box(&model), &c)
        .unwrap()
        .result
        .freqs_hz
}

/// A modes job inside a study: the structural system of its n is shared by
/// every (pm, px) job, so a job is the eigen solve.
#[divan::bench(args = [20, 80, 160])]
fn modes_job_in_study(bencher: divan::Bencher, elements: usize) {
    let sys = system(elements);
    bencher.bench(|| {
        sys.lowest_frequencies_hz(Prestress::new(0.5, 0.0), 10)
            .unwrap()
    });
}

/// The dense oracle (every eigenpair) on the same systems, for comparison.
#[divan::bench(args = [20, 80, 160])]
fn modes_dense_oracle(bencher: divan::Bencher, elements: usize) {
    let sys = system(elements);
    bencher.bench(|| sys.frequencies_hz(Prestress::new(0.5, 0.0)).unwrap());
}

/// A whole flutter job: build, the lowest `modes` modes, modal projection and
/// onset search.
#[divan::bench(args = [(20, 10), (80, 10), (160, 20)])]
fn flutter_job(args: (usize, usize)) -> Option<f64> {
    let (elements, modes) = args;
    let sys = system(divan::black_box(elements));
    let aero = AeroelasticSystem::new(
        &sys,
        Prestress::new(0.5, 0.0),
        &Flow::classical(3.0, 8400.0),
        modes,
    )
    .unwrap();
    aero.critical_p_inf(&FlutterOptions {
        modes,
        ..FlutterOptions::default()
    })
    .unwrap()
    .p_inf_crit
}

/// A flutter job as a study runs it: one Lanczos solve and one modal
/// projection for the check basis (30 modes), the onset in its lowest 20 and
/// again in all 30 (`basis_change`).
#[divan::bench]
fn flutter_job_with_basis_check_160_elements() -> (Option<f64>, Option<f64>) {
    let sys = system(divan::black_box(160));
    let p = Prestress::new(0.5, 0.0);
    let flow = Flow::classical(3.0, 8400.0);
    let eig = AeroelasticSystem::in_vacuo_basis(&sys, p, 30).unwrap();
    let full = AeroelasticSystem::from_eigen(&sys, &eig, 30, &flow).unwrap();
    let onset = |modes: usize| {
        full.leading(modes)
            .critical_p_inf(&FlutterOptions {
                modes,
                ..FlutterOptions::default()
            })
            .unwrap()
            .p_inf_crit
    };
    (onset(20), onset(30))
}

/// The onset search alone on a prebuilt modal system (counts the eigen solves).
#[divan::bench]
fn flutter_search_only(bencher: divan::Bencher) {
    let sys = system(20);
    let aero = AeroelasticSystem::new(
        &sys,
        Prestress::new(0.5, 0.0),
        &Flow::classical(3.0, 8400.0),
        10,
    )
    .unwrap();
    bencher.bench(|| {
        aero.critical_p_inf(&FlutterOptions::default())
            .unwrap()
            .eigen_solves
    });
}
