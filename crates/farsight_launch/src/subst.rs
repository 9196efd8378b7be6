//! ros2 launch substitutions in strings: `$(var name)`, `$(env NAME)`, `$(env NAME default)` and
//! `$(find-pkg-share pkg)`. Anything else inside `$( )` is an error rather than text passed through, so a typo
//! never reaches a node as a literal `$(...)`.

use std::collections::BTreeMap;
use std::path::Path;

/// What substitutions can see while one launch file is evaluated.
pub(crate) struct Scope<'a> {
    /// Launch arguments declared so far (ros2 launch evaluates entities in order).
    pub vars: &'a BTreeMap<String, String>,
    /// What `$(find-pkg-share <any package>)` expands to; see [`crate::LoadOptions::share_root`].
    pub share_root: &'a Path,
}

/// Expands every substitution in `text`. The error is a message without position; the caller knows where
/// `text` came from.
pub(crate) fn substitute(text: &str, scope: &Scope<'_>) -> Result<String, String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("$(") {
        out.push_str(&rest[..start]);
        let body_and_rest = &rest[start + 2..];
        let end = body_and_rest
            .find(')')
            .ok_or_else(|| format!("unterminated substitution `{}`", &rest[start..]))?;
        let body = &body_and_rest[..end];
        if body.contains("$(") {
            return Err(format!(
                "nested substitutions are not supported: `{}`",
                &rest[start..]
            ));
        }
        out.push_str(&expand(body, scope)?);
        rest = &body_and_rest[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn expand(body: &str, scope: &Scope<'_>) -> Result<String, String> {
    let words = split_words(body)?;
    let whole = format!("$({body})");
    match words.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["var", name] => scope.vars.get(*name).cloned().ok_or_else(|| {
            let declared = scope.vars.keys().map(String::as_str).collect::<Vec<_>>().join(", ");
            format!("unknown launch argument `{name}` in `{whole}` (declared before this point: [{declared}])")
        }),
        ["env", name] => std::env::var(name)
            .map_err(|_| format!("environment variable `{name}` is not set or not UTF-8 in `{whole}`")),
        ["env", name, default] => Ok(std::env::var(name).unwrap_or_else(|_| (*default).to_owned())),
        ["find-pkg-share", _pkg] => Ok(scope.share_root.display().to_string()),
        ["var" | "env" | "find-pkg-share", ..] => Err(format!("wrong number of arguments in `{whole}`")),
        _ => Err(format!("unsupported substitution `{whole}`; farsight supports var, env and find-pkg-share")),
    }
}

/// Splits on whitespace; a word in single quotes may contain spaces (`$(env NAME 'a b')`), as in ros2 launch.
fn split_words(body: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut chars = body.trim().chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '\'' {
            chars.next();
            let word: String = chars.by_ref().take_while(|&c| c != '\'').collect();
            words.push(word);
        } else {
            let mut word = String::new();
            while let Some(&c) = chars.peek().filter(|c| !c.is_whitespace()) {
                word.push(c);
                chars.next();
            }
            words.push(word);
        }
    }
    if body.matches('\'').count() % 2 == 1 {
        return Err(format!("unbalanced quote in `$({body})`"));
    }
    Ok(words)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_vars(f: impl FnOnce(&Scope<'_>)) {
        let vars = BTreeMap::from([
            ("rate".to_owned(), "10.0".to_owned()),
            ("ns".to_owned(), "demo".to_owned()),
        ]);
        f(&Scope {
            vars: &vars,
            share_root: Path::new("/repo"),
        });
    }

    #[test]
    fn expands_var_env_and_find_pkg_share_in_place() {
        with_vars(|scope| {
            assert_eq!(substitute("$(var rate)", scope).unwrap(), "10.0");
            assert_eq!(
                substitute("/$(var ns)/x_$(var rate)_y", scope).unwrap(),
                "/demo/x_10.0_y"
            );
            assert_eq!(
                substitute("$(find-pkg-share farsight_demo)/params/a.yaml", scope).unwrap(),
                "/repo/params/a.yaml"
            );
            let path = std::env::var("PATH").unwrap();
            assert_eq!(substitute("$(env PATH)", scope).unwrap(), path);
            assert_eq!(
                substitute("$(env FARSIGHT_SURELY_UNSET_42 fallback)", scope).unwrap(),
                "fallback"
            );
            assert_eq!(
                substitute("$(env FARSIGHT_SURELY_UNSET_42 'two words')", scope).unwrap(),
                "two words"
            );
            assert_eq!(
                substitute("no substitution", scope).unwrap(),
                "no substitution"
            );
        });
    }

    #[test]
    fn rejects_what_it_cannot_expand() {
        with_vars(|scope| {
            let err = |s| substitute(s, scope).unwrap_err();
            assert!(err("$(var nope)").contains("unknown launch argument `nope`"));
            assert!(err("$(var nope)").contains("[ns, rate]"));
            assert!(err("$(env FARSIGHT_SURELY_UNSET_42)").contains("is not set"));
            assert!(err("$(var rate").contains("unterminated"));
            assert!(err("$(var $(var ns))").contains("nested"));
            assert!(err("$(dirname)").contains("unsupported substitution `$(dirname)`"));
            assert!(err("$(var a b)").contains("wrong number of arguments"));
            assert!(err("$(env A 'b)").contains("unbalanced quote"));
        });
    }
}
