//! How `brisance run` and `brisance validate` report an error found while the initial
//! state is built, after validation (docs/case-file.md section 15).

/// Stop on an error found while the initial state is built (exit status 2, like a
/// validation error). Where its message starts with a key of the case file, the key's line
/// is given as validation gives it: `error: FILE:LINE: key `KEY`: setup failed: ...`; a key
/// that `--set` gave has no line in the file, as in validation.
pub(crate) fn refuse_setup(case: &std::path::Path, e: &brisance::RunError, set: &[String]) -> ! {
    if crate::process_rank() != 0 {
        // every rank meets the same error; rank 0 reports it
        std::process::exit(2);
    }
    let text = std::fs::read_to_string(case).unwrap_or_default();
    let shown = case.display();
    match e {
        brisance::RunError::Setup(m) => match brisance::case::locate_message(&text, m) {
            Some((line, key)) => {
                let rest = &m[key.len() + 2..];
                let from_command_line = set.iter().any(|s| {
                    s.split('=')
                        .next()
                        .is_some_and(|k| key.starts_with(k.trim()))
                });
                if from_command_line {
                    eprintln!(
                        "error: {shown}: key `{key}`: setup failed: {rest} (value set on the command line)"
                    );
                } else {
                    eprintln!("error: {shown}:{line}: key `{key}`: setup failed: {rest}");
                }
            }
            None => eprintln!("error: {shown}: {e}"),
        },
        _ => eprintln!("error: {shown}: {e}"),
    }
    std::process::exit(2);
}
