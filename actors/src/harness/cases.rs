//! Property tests for users: proptest strategies for scenarios (seeds, latencies, loss,
//! obstacle fields) over a base scenario file, run by the harness, and a failure report that
//! ends in the minimal failing scenario as a TOML file plus the `skyrelay run` command that
//! reproduces it.
//!
//! ```no_run
//! use proptest::prelude::*;
//! use skyrelay_actors::harness::cases::{CaseSpace, cases};
//! use skyrelay_actors::harness::Engine;
//!
//! proptest! {
//!     #![proptest_config(ProptestConfig::with_cases(8))]
//!     #[test]
//!     fn the_relay_completes(case in cases("scenarios/relay.toml", CaseSpace::default())) {
//!         case.check(Engine::Actors, |sim| {
//!             let summary = sim.run_to_end().map_err(|e| e.to_string())?;
//!             match summary.outcome {
//!                 skyrelay::mission::OutcomeKind::Completed => Ok(()),
//!                 _ => Err(summary.reason),
//!             }
//!         })?;
//!     }
//! }
//! ```
//!
//! When a case fails, proptest shrinks it (lower latency and loss, fewer and smaller blocks,
//! smaller seeds) to the smallest case that still fails; its message holds that scenario's
//! TOML, the file it was written to and the command to run it again.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use super::{Engine, Sim, SimBuilder};
use skyrelay::scenario::ScenarioError;

/// One extra box obstacle, in the scenario's ENU frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Centre, ENU [m].
    pub center_enu: [f64; 3],
    /// Half sizes along east, north, up [m].
    pub half_extents: [f64; 3],
}

/// What a case may vary, and how far.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpace {
    /// Largest one-way latency of every link [s] (drawn on a 1 ms grid).
    pub max_latency_s: f64,
    /// Largest loss probability of every link (drawn on a 0.5 % grid).
    pub max_loss: f64,
    /// Most extra boxes.
    pub max_blocks: usize,
    /// Where the boxes' centres lie, ENU min and max corners [m].
    pub block_region_enu: ([f64; 3], [f64; 3]),
    /// Largest box half size [m].
    pub max_half_extent_m: f64,
    /// Largest seed drawn (seeds shrink towards 0).
    pub max_seed: u64,
}

impl Default for CaseSpace {
    fn default() -> Self {
        CaseSpace {
            max_latency_s: 0.8,
            max_loss: 0.1,
            max_blocks: 0,
            block_region_enu: ([0.0; 3], [22.0, 22.0, 22.0]),
            max_half_extent_m: 1.5,
            max_seed: 1_000_000,
        }
    }
}

/// One drawn scenario: a base file with a seed, every link's latency and loss, and extra
/// boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioCase {
    /// The base scenario file.
    pub base: PathBuf,
    /// The seed.
    pub seed: u64,
    /// Every link's one-way latency [s].
    pub latency_s: f64,
    /// Every link's loss probability.
    pub loss: f64,
    /// Extra boxes.
    pub blocks: Vec<Block>,
}

/// Seeds in `0..=max`, shrinking towards 0.
pub fn seeds(max: u64) -> impl Strategy<Value = u64> {
    0..=max
}

/// Latencies in `[0, max_s]` on a 1 ms grid [s], shrinking towards 0.
pub fn latencies(max_s: f64) -> impl Strategy<Value = f64> {
    let steps = (max_s.max(0.0) * 1000.0).round() as u32;
    (0..=steps).prop_map(|ms| f64::from(ms) / 1000.0)
}

/// Loss probabilities in `[0, max]` on a 0.5 % grid, shrinking towards 0.
pub fn losses(max: f64) -> impl Strategy<Value = f64> {
    let steps = (max.clamp(0.0, 1.0) * 200.0).round() as u32;
    (0..=steps).prop_map(|s| f64::from(s) / 200.0)
}

/// Up to `max_count` boxes with centres in the region and half sizes in
/// `[0.1, max_half_m]`, shrinking towards fewer and smaller.
pub fn blocks(
    region_enu: ([f64; 3], [f64; 3]),
    max_half_m: f64,
    max_count: usize,
) -> impl Strategy<Value = Vec<Block>> {
    let (lo, hi) = region_enu;
    let axis = move |i: usize| lo[i]..=hi[i].max(lo[i]);
    let half = 0.1..=max_half_m.max(0.1);
    let block = (
        (axis(0), axis(1), axis(2)),
        (half.clone(), half.clone(), half),
    )
        .prop_map(|((x, y, z), (a, b, c))| Block {
            center_enu: [round_mm(x), round_mm(y), round_mm(z)],
            half_extents: [round_mm(a), round_mm(b), round_mm(c)],
        });
    proptest::collection::vec(block, 0..=max_count)
}

/// Cases over the scenario file `base`, within `space`.
pub fn cases(base: impl AsRef<Path>, space: CaseSpace) -> impl Strategy<Value = ScenarioCase> {
    let base = base.as_ref().to_path_buf();
    (
        seeds(space.max_seed),
        latencies(space.max_latency_s),
        losses(space.max_loss),
        blocks(
            space.block_region_enu,
            space.max_half_extent_m,
            space.max_blocks,
        ),
    )
        .prop_map(move |(seed, latency_s, loss, blocks)| ScenarioCase {
            base: base.clone(),
            seed,
            latency_s,
            loss,
            blocks,
        })
}

fn round_mm(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

impl ScenarioCase {
    /// The scenario as one self-contained TOML file: the base file with this case's seed,
    /// latency and loss on `[comms]` and on every `[[comms.link]]`, and its boxes appended
    /// to `[[world.boxes]]`.
    pub fn to_toml(&self) -> anyhow::Result<String> {
        let text = std::fs::read_to_string(&self.base)
            .with_context(|| format!("reading {}", self.base.display()))?;
        let mut doc: toml::Table = text
            .parse()
            .with_context(|| format!("parsing {}", self.base.display()))?;
        let seed = i64::try_from(self.seed).context("seed: beyond a TOML integer")?;
        doc.insert("seed".into(), toml::Value::Integer(seed));
        let comms = table(&mut doc, "comms")?;
        comms.insert("latency_s".into(), self.latency_s.into());
        comms.insert("loss".into(), self.loss.into());
        if let Some(toml::Value::Array(links)) = comms.get_mut("link") {
            for link in links.iter_mut().filter_map(toml::Value::as_table_mut) {
                link.insert("latency_s".into(), self.latency_s.into());
                link.insert("loss".into(), self.loss.into());
            }
        }
        if !self.blocks.is_empty() {
            let world = table(&mut doc, "world")?;
            let boxes = world
                .entry("boxes")
                .or_insert_with(|| toml::Value::Array(Vec::new()));
            let boxes = boxes
                .as_array_mut()
                .context("world.boxes: not an array of tables")?;
            for (i, b) in self.blocks.iter().enumerate() {
                let mut t = toml::Table::new();
                t.insert("name".into(), format!("case-box-{}", i + 1).into());
                t.insert("center".into(), floats(&b.center_enu));
                t.insert("half_extents".into(), floats(&b.half_extents));
                boxes.push(toml::Value::Table(t));
            }
        }
        let name = self.base_name();
        let header = format!(
            "# A scenario drawn by skyrelay_actors::harness::cases from {} (seed {}, latency \
             {} s, loss {}, {} extra boxes).\n",
            name,
            self.seed,
            self.latency_s,
            self.loss,
            self.blocks.len()
        );
        Ok(header + &toml::to_string(&doc).context("writing the case's TOML")?)
    }

    /// The base file's name without its extension, which labels the case.
    fn base_name(&self) -> String {
        self.base
            .file_stem()
            .map_or_else(|| "case".to_owned(), |s| s.to_string_lossy().into_owned())
    }

    /// A builder for this case's mission.
    pub fn builder(&self) -> anyhow::Result<SimBuilder> {
        let name = self.base_name();
        Ok(SimBuilder::from_toml(self.to_toml()?, name))
    }

    /// Writes the case's TOML into `dir` (created if missing), named by its content, and
    /// returns the path.
    pub fn write(&self, dir: &Path) -> anyhow::Result<PathBuf> {
        let text = self.to_toml()?;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(format!(
            "case-{:016x}.toml",
            crate::recorder::fnv1a64(text.as_bytes())
        ));
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        Ok(path)
    }

    /// Builds the case's mission on `engine` and runs `test` on it. A case the scenario
    /// validation refuses (a box over a pickup, say) is rejected, not failed; a failing
    /// test writes the case to [`case_dir`] and fails with its TOML and the command that
    /// reproduces it.
    pub fn check(
        &self,
        engine: Engine,
        test: impl FnOnce(&mut Sim) -> Result<(), String>,
    ) -> Result<(), TestCaseError> {
        let built = self.builder().and_then(|b| b.engine(engine).build());
        let mut sim = match built {
            Ok(sim) => sim,
            Err(e)
                if e.chain()
                    .any(|c| c.downcast_ref::<ScenarioError>().is_some()) =>
            {
                return Err(TestCaseError::reject(format!("{e:#}")));
            }
            Err(e) => return Err(self.failure(&format!("the mission could not start: {e:#}"))),
        };
        test(&mut sim).map_err(|why| self.failure(&why))
    }

    /// The failure message of this case: why, the TOML, where it was written, the command.
    pub fn failure(&self, why: &str) -> TestCaseError {
        let text = self
            .to_toml()
            .unwrap_or_else(|e| format!("# could not render the case: {e:#}\n"));
        let written = self.write(&case_dir());
        let (path, command) = match &written {
            Ok(p) => (p.display().to_string(), reproduce_command(p, self.seed)),
            Err(e) => (format!("(not written: {e:#})"), String::new()),
        };
        TestCaseError::fail(format!(
            "{why}\n\n--- the scenario ({path}) ---\n{text}--- reproduce with ---\n{command}\n"
        ))
    }
}

/// Where failing cases are written: `$SKYRELAY_CASE_DIR`, else `skyrelay-cases` in the
/// system's temporary directory.
pub fn case_dir() -> PathBuf {
    std::env::var_os("SKYRELAY_CASE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("skyrelay-cases"))
}

/// The `skyrelay run` command for the scenario at `path` with `seed` (POSIX-quoted), and
/// its form from a checkout.
pub fn reproduce_command(path: &Path, seed: u64) -> String {
    let p = crate::sweep::run::reproduce_command(path, seed, &[]);
    let args = p.strip_prefix("skyrelay ").unwrap_or(&p);
    format!("{p}\n(from a checkout: cargo run --release -- {args})")
}

fn table<'a>(doc: &'a mut toml::Table, key: &str) -> anyhow::Result<&'a mut toml::Table> {
    doc.entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .with_context(|| format!("{key}: not a table"))
}

fn floats(v: &[f64; 3]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
}
