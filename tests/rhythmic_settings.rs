//! The user-facing options of rhythmic learning (`sdmp::rhythmic::RhythmicSettings`, shared
//! by `sdmp-sweep learn --rhythmic` and Python's `sdmp.learn(..., rhythmic=True)`) and the
//! default rollout (`RhythmicSpec::nominal`, shared by `sdmp-sweep rollout` and Python).

use sdmp::learn::StyleCount;
use sdmp::rhythmic::{
    self, phase_origin_from_text, PeriodSchedule, PhaseOrigin, RhythmicConfig, RhythmicSettings,
    RhythmicSpec,
};
use sdmp::rollout::StyleSchedule;

use crate::rhythmic::{demos_of, walks};

#[test]
fn default_settings_are_the_default_config_and_each_option_lands() {
    assert_eq!(
        RhythmicSettings::default().config().unwrap(),
        RhythmicConfig::default()
    );
    let cfg = RhythmicSettings {
        styles: Some(3),
        kernels: Some(30),
        alpha_z: 20.0,
        skip_cycles: Some(1),
        phase_origin: Some("knee:min".into()),
        ..RhythmicSettings::default()
    }
    .config()
    .unwrap();
    assert_eq!(cfg.styles, StyleCount::Fixed(3));
    assert_eq!(cfg.kernels, 30);
    // beta_z follows alpha_z / 4 (critical damping) unless given
    assert_eq!((cfg.alpha_z, cfg.beta_z), (20.0, 5.0));
    assert_eq!(cfg.skip_cycles, Some(1));
    assert_eq!(
        cfg.phase_origin,
        PhaseOrigin::Landmark {
            dof: "knee".into(),
            max: false
        }
    );
    let e = RhythmicSettings {
        energy: Some(0.9),
        ..RhythmicSettings::default()
    };
    assert_eq!(e.config().unwrap().styles, StyleCount::Energy(0.9));
    let both = RhythmicSettings {
        styles: Some(2),
        ..e
    };
    let msg = both.config().unwrap_err().to_string();
    assert!(
        msg.contains("--styles") && msg.contains("not both"),
        "{msg}"
    );
}

#[test]
fn phase_origin_text() {
    assert_eq!(
        phase_origin_from_text(None).unwrap(),
        PhaseOrigin::Correlation
    );
    // the last colon splits, so a joint name may hold one
    assert_eq!(
        phase_origin_from_text(Some("leg:hip:max")).unwrap(),
        PhaseOrigin::Landmark {
            dof: "leg:hip".into(),
            max: true
        }
    );
    for bad in ["hip", "hip:top", "hip:"] {
        let msg = phase_origin_from_text(Some(bad)).unwrap_err().to_string();
        assert!(
            msg.contains("--phase-origin") && msg.contains(bad),
            "{bad}: {msg}"
        );
    }
}

#[test]
fn the_nominal_spec_is_the_nominal_walk_for_three_cycles() {
    let (m, _) = rhythmic::learn(&demos_of(&walks()), &RhythmicConfig::default()).unwrap();
    let sp = RhythmicSpec::nominal(&m);
    assert_eq!(
        sp.style,
        StyleSchedule::Constant(m.styles[m.nominal].clone())
    );
    assert_eq!(sp.period, PeriodSchedule::Constant(m.period));
    assert_eq!(m.period, m.demos[m.nominal].period);
    assert_eq!(
        (sp.phase, sp.cycles, sp.dt),
        (0.0, 3.0, m.demos[m.nominal].dt)
    );
    assert_eq!((sp.start.as_ref(), &sp.anchor), (None, &m.anchor));
    let r = rhythmic::rollout(&m, &sp).unwrap();
    // 3 cycles of the nominal period at its sample interval
    let end = *r.trajectory.t.last().unwrap();
    assert!((end - 3.0 * m.period).abs() <= 0.5 * sp.dt, "{end}");
}
