//! Which rows of a sweep a process runs: shard `i/n` from the command line or from a
//! cluster scheduler's environment (a Slurm job array, a Kubernetes Indexed Job).

/// Shard `index` of `count`: the runs whose index leaves `index` when divided by `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole sweep.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// `i/n` with 0 <= i < n.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (index, count) = text
            .split_once('/')
            .ok_or_else(|| format!("--shard {text}: expected i/n, e.g. 0/4"))?;
        let number = |part: &str, what: &str| {
            part.trim()
                .parse::<u64>()
                .map_err(|_| format!("--shard {text}: {what} `{part}` is not a whole number"))
        };
        Shard::new(number(index, "the shard")?, number(count, "the count")?)
            .map_err(|why| format!("--shard {text}: {why}"))
    }

    fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "a shard is i/n with 0 <= i < n (got {index}/{count})"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard a cluster scheduler gives this process, if any: a Slurm job array
    /// (`SLURM_ARRAY_TASK_ID`, counted from `SLURM_ARRAY_TASK_MIN`, of
    /// `SLURM_ARRAY_TASK_COUNT`) or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`, of
    /// `count`, or of `WORKCELL_SHARDS` when `count` is not given).
    pub fn from_environment(
        variable: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Option<Shard>, String> {
        let number = |name: &str| -> Result<Option<u64>, String> {
            variable(name)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| format!("{name}={v} is not a whole number"))
                })
                .transpose()
        };
        if let Some(task) = number("SLURM_ARRAY_TASK_ID")? {
            let first = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let tasks = match count {
                Some(count) => count,
                None => number("SLURM_ARRAY_TASK_COUNT")?
                    .ok_or("SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT")?,
            };
            let index = task
                .checked_sub(first)
                .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
            return Shard::new(index, tasks).map(Some);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let tasks = match count {
                Some(count) => count,
                None => number("WORKCELL_SHARDS")?.ok_or(
                    "JOB_COMPLETION_INDEX is set: give the job's completions with --shard-count \
                     or WORKCELL_SHARDS",
                )?,
            };
            return Shard::new(index, tasks).map(Some);
        }
        Ok(None)
    }

    /// How many of the runs `0..runs` belong to this shard.
    pub fn runs_of(&self, runs: u64) -> u64 {
        runs / self.count + u64::from(self.index < runs % self.count)
    }

    /// Whether run `run` belongs to this shard.
    pub fn owns(&self, run: u64) -> bool {
        run % self.count == self.index
    }

    /// The file-name stem of this shard's parts.
    pub fn stem(&self, family: &str) -> String {
        format!("{family}.shard-{}-of-{}", self.index, self.count)
    }
}
