//! Option values checked where clap parses them, so that a bad value is a usage error (exit 2) whose one
//! line names the option and what it allows. Combinations of options are checked by the subcommands.

use mocapseg::understand::episodes::MAX_WINDOW;

fn number<T: std::str::FromStr>(s: &str, what: &str) -> Result<T, String> {
    s.trim().parse().map_err(|_| format!("expected {what}"))
}

/// An integer of at least 1.
pub fn at_least_1(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if v >= 1 && v <= usize::MAX as i128 => Ok(v as usize),
        Ok(_) => Err("must be a whole number of at least 1".into()),
        Err(_) => Err("expected a whole number of at least 1".into()),
    }
}

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v: f64 = number(s, "a positive number")?;
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err("must be a positive (finite) number".into()) }
}

/// A finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v: f64 = number(s, "a number of at least 0")?;
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err("must be a finite number of at least 0".into()) }
}

/// A Voting Experts window: 2 to [`MAX_WINDOW`] symbols.
pub fn window(s: &str) -> Result<usize, String> {
    let allowed = format!("must be a whole number from 2 to {MAX_WINDOW}");
    match s.trim().parse::<i128>() {
        Ok(v) if (2..=MAX_WINDOW as i128).contains(&v) => Ok(v as usize),
        _ => Err(allowed),
    }
}

/// `--shard`: a fixed `I/N` or `auto` (from the job scheduler's environment).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shard {
    /// Shard `i` (1-based) of `n`.
    Fixed { i: usize, n: usize },
    /// Read from the environment ([`from_env`]).
    Auto,
}

/// Parses `I/N` (1 <= I <= N) or `auto`.
pub fn shard(s: &str) -> Result<Shard, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        return Ok(Shard::Auto);
    }
    let bad = || "expected I/N with 1 <= I <= N (e.g. 2/8), or auto".to_string();
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i == 0 || i > n {
        return Err(bad());
    }
    Ok(Shard::Fixed { i, n })
}

/// The scheduler variables `--shard auto` reads, in the order tried.
pub const SCHEDULER_VARIABLES: &str = "SLURM_ARRAY_TASK_ID (Slurm), JOB_COMPLETION_INDEX (Kubernetes Indexed Job), \
     AWS_BATCH_JOB_ARRAY_INDEX (AWS Batch), SGE_TASK_ID (SGE)";

/// The shard `(i, n)` (1-based i) of this array task, from the environment `var` gives: Slurm
/// (`SLURM_ARRAY_TASK_ID`, `_MIN`, `_MAX`, `_COUNT`; evenly stepped arrays), Kubernetes Indexed Jobs
/// (`JOB_COMPLETION_INDEX`, 0-based, with `count` = the Job's completions), AWS Batch
/// (`AWS_BATCH_JOB_ARRAY_INDEX`, 0-based, with `count` = the array size; `AWS_BATCH_JOB_ARRAY_SIZE` if
/// set), SGE (`SGE_TASK_ID`, `SGE_TASK_FIRST`, `SGE_TASK_LAST`, `SGE_TASK_STEPSIZE`). The first scheduler
/// whose index variable is set decides; none set, or values that do not fit, is an error naming them.
pub fn from_env(
    var: impl Fn(&str) -> Option<String>,
    count: Option<usize>,
) -> Result<(usize, usize), String> {
    let get = |name: &str| -> Result<Option<i64>, String> {
        match var(name).map(|v| v.trim().to_string()).filter(|v| !v.is_empty() && v != "undefined") {
            None => Ok(None),
            Some(v) => v.parse::<i64>().map(Some).map_err(|_| format!("{name}={v} is not a whole number")),
        }
    };
    let need = |name: &str| -> Result<i64, String> { get(name)?.ok_or_else(|| format!("{name} is not set")) };
    let done = |index: i64, n: i64, how: &str| -> Result<(usize, usize), String> {
        if n < 1 || index < 0 || index >= n {
            return Err(format!("{how}: task index {index} is not within 0..{n}"));
        }
        if let Some(c) = count
            && c as i64 != n
        {
            return Err(format!("{how} says {n} tasks, --shard-count says {c}"));
        }
        Ok((index as usize + 1, n as usize))
    };
    // evenly stepped ids first..=last: index (id - first) / step of (last - first) / step + 1
    let stepped = |id: i64, first: i64, last: i64, step: i64, how: &str| -> Result<(usize, usize), String> {
        if step < 1 || last < first || (id - first) % step != 0 {
            return Err(format!("{how}: task {id} is not one of {first}..={last} in steps of {step}"));
        }
        done((id - first) / step, (last - first) / step + 1, how)
    };
    if let Some(id) = get("SLURM_ARRAY_TASK_ID")? {
        let how = "Slurm array";
        let (min, max) = (need("SLURM_ARRAY_TASK_MIN")?, need("SLURM_ARRAY_TASK_MAX")?);
        let n = need("SLURM_ARRAY_TASK_COUNT")?;
        let step = match get("SLURM_ARRAY_TASK_STEP")? {
            Some(s) => s,
            None if n <= 1 => 1,
            None if (max - min) % (n - 1) == 0 => (max - min) / (n - 1),
            None => {
                return Err(format!(
                    "{how}: ids {min}..={max} with {n} tasks are not evenly stepped; use --array=A-B[:S]"
                ));
            }
        };
        let (i, m) = stepped(id, min, max, step, how)?;
        if m as i64 != n {
            return Err(format!(
                "{how}: ids {min}..={max} step {step} are {m} tasks, SLURM_ARRAY_TASK_COUNT={n}"
            ));
        }
        return Ok((i, m));
    }
    if let Some(index) = get("JOB_COMPLETION_INDEX")? {
        let how = "Kubernetes Indexed Job";
        let n = count.ok_or_else(|| format!("{how}: give --shard-count N (the Job's completions)"))?;
        return done(index, n as i64, how);
    }
    if let Some(index) = get("AWS_BATCH_JOB_ARRAY_INDEX")? {
        let how = "AWS Batch array";
        let n = match (get("AWS_BATCH_JOB_ARRAY_SIZE")?, count) {
            (Some(n), _) => n,
            (None, Some(c)) => c as i64,
            (None, None) => return Err(format!("{how}: give --shard-count N (the array size)")),
        };
        return done(index, n, how);
    }
    if let Some(id) = get("SGE_TASK_ID")? {
        let how = "SGE array";
        let (first, last) = (need("SGE_TASK_FIRST")?, need("SGE_TASK_LAST")?);
        let step = get("SGE_TASK_STEPSIZE")?.unwrap_or(1);
        return stepped(id, first, last, step, how);
    }
    Err(format!("--shard auto: no job array found in the environment (looked for {SCHEDULER_VARIABLES})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn values_refuse_what_they_do_not_allow() {
        assert_eq!(at_least_1("3"), Ok(3));
        assert!(at_least_1("0").is_err() && at_least_1("-1").is_err() && at_least_1("x").is_err());
        assert_eq!(positive("0.5"), Ok(0.5));
        assert!(positive("0").is_err() && positive("nan").is_err() && positive("inf").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-1").is_err() && non_negative("NaN").is_err());
        assert_eq!(window("2"), Ok(2));
        assert_eq!(window(&MAX_WINDOW.to_string()), Ok(MAX_WINDOW));
        assert!(window("0").is_err() && window("1").is_err() && window("100").is_err());
        assert_eq!(shard("2/8"), Ok(Shard::Fixed { i: 2, n: 8 }));
        assert_eq!(shard("AUTO"), Ok(Shard::Auto));
        assert!(
            shard("0/3").is_err() && shard("4/3").is_err() && shard("1/0").is_err() && shard("3").is_err()
        );
    }

    #[test]
    fn every_scheduler_gives_its_shard() {
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "13"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(from_env(env(&slurm), None), Ok((3, 4)));
        let k8s = [("JOB_COMPLETION_INDEX", "0")];
        assert_eq!(from_env(env(&k8s), Some(5)), Ok((1, 5)));
        assert!(from_env(env(&k8s), None).unwrap_err().contains("--shard-count"));
        let aws = [("AWS_BATCH_JOB_ARRAY_INDEX", "9")];
        assert_eq!(from_env(env(&aws), Some(10)), Ok((10, 10)));
        assert!(from_env(env(&aws), Some(9)).is_err());
        let sge = [
            ("SGE_TASK_ID", "5"),
            ("SGE_TASK_FIRST", "1"),
            ("SGE_TASK_LAST", "9"),
            ("SGE_TASK_STEPSIZE", "2"),
        ];
        assert_eq!(from_env(env(&sge), None), Ok((3, 5)));
        let undefined = [("SGE_TASK_ID", "undefined")];
        assert!(from_env(env(&undefined), None).unwrap_err().contains("no job array"));
        let sparse = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert!(from_env(env(&sparse), None).unwrap_err().contains("evenly"));
    }
}
