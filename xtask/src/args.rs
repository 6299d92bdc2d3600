//! The arguments of one task: options by name (`--trials 3`, `--update-golden`), the rest positional. Every error
//! is a [`UsageError`] that names the argument and what was expected; `main` adds the task's usage line to those.

use std::str::FromStr;

/// A task was called with arguments it cannot take.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Returns early with a [`UsageError`].
macro_rules! usage {
    ($($t:tt)*) => { return Err(anyhow::Error::new($crate::args::UsageError(format!($($t)*)))) };
}
pub(crate) use usage;

/// A task's arguments, consumed option by option; [`Args::finish`] refuses whatever no option took.
pub struct Args {
    items: Vec<String>,
}

impl Args {
    pub fn new(args: &[String]) -> Self {
        Self { items: args.to_vec() }
    }

    /// Whether the flag `name` was given (every occurrence is taken).
    pub fn flag(&mut self, name: &str) -> bool {
        let before = self.items.len();
        self.items.retain(|a| a != name);
        self.items.len() != before
    }

    /// Every value of the option `name` (`name VALUE`, given any number of times), parsed.
    pub fn values<T: FromStr>(&mut self, name: &str, expected: &str) -> anyhow::Result<Vec<T>>
    where
        T::Err: std::fmt::Display,
    {
        let mut out = Vec::new();
        while let Some(i) = self.items.iter().position(|a| a == name) {
            let Some(text) = self.items.get(i + 1).filter(|v| !v.starts_with("--")).cloned() else {
                usage!("{name} needs {expected}");
            };
            match text.parse() {
                Ok(v) => out.push(v),
                Err(e) => usage!("{name} needs {expected}, got `{text}` ({e})"),
            }
            self.items.drain(i..=i + 1);
        }
        Ok(out)
    }

    /// The value of the option `name`, if given (at most once).
    pub fn value<T: FromStr>(&mut self, name: &str, expected: &str) -> anyhow::Result<Option<T>>
    where
        T::Err: std::fmt::Display,
    {
        let mut all = self.values(name, expected)?;
        if all.len() > 1 {
            usage!("{name} given {} times", all.len());
        }
        Ok(all.pop())
    }

    /// Every value of the option `name`, each split at commas (`--only a,b --only c`: a, b, c).
    pub fn list(&mut self, name: &str, expected: &str) -> anyhow::Result<Vec<String>> {
        let all = self.values::<String>(name, expected)?;
        Ok(all.iter().flat_map(|v| v.split(',')).filter(|s| !s.is_empty()).map(str::to_string).collect())
    }

    /// The positional arguments left; an option nobody took is an error.
    pub fn finish(self) -> anyhow::Result<Vec<String>> {
        if let Some(unknown) = self.items.iter().find(|a| a.starts_with("--")) {
            usage!("unknown option `{unknown}`");
        }
        Ok(self.items)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Args {
        Args::new(&s.split_whitespace().map(str::to_string).collect::<Vec<_>>())
    }

    #[test]
    fn options_flags_and_positionals() {
        let mut a = args("5000 --threads 2 --only a,b --check --only c 50000");
        assert_eq!(a.list("--only", "names").unwrap(), ["a", "b", "c"]);
        assert!(a.flag("--check"));
        assert_eq!(a.value::<usize>("--threads", "a number").unwrap(), Some(2));
        assert_eq!(a.value::<usize>("--threads", "a number").unwrap(), None);
        assert_eq!(a.finish().unwrap(), ["5000", "50000"]);
    }

    #[test]
    fn errors_name_the_option() {
        let e = args("--threads two").value::<usize>("--threads", "a number").unwrap_err();
        assert_eq!(e.to_string(), "--threads needs a number, got `two` (invalid digit found in string)");
        assert!(e.is::<UsageError>());
        let e = args("--threads").value::<usize>("--threads", "a number").unwrap_err();
        assert_eq!(e.to_string(), "--threads needs a number");
        let e = args("--threads 1 --threads 2").value::<usize>("--threads", "a number").unwrap_err();
        assert_eq!(e.to_string(), "--threads given 2 times");
        assert_eq!(args("a --frobnicate").finish().unwrap_err().to_string(), "unknown option `--frobnicate`");
    }
}
