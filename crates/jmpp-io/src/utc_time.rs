//! UTC calendar times as Unix seconds, for the time fields of SBS-1 lines and `--start-time`.
//!
//! The proleptic Gregorian day count is Howard Hinnant's `days_from_civil`
//! (<https://howardhinnant.github.io/date_algorithms.html>); no leap seconds, as Unix time.

/// Days from 1970-01-01 to `year-month-day` (proleptic Gregorian).
pub(crate) fn days_from_civil(year: i64, month: u32, day: u32) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let m = i64::from(month);
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(day) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Years a receiver's time can be in (a corrupt year, e.g. 99999, would make every later fix
/// of the aircraft look older than it).
const YEARS: std::ops::RangeInclusive<i64> = 1970..=2099;

/// `YYYY-MM-DD` or `YYYY/MM/DD` as (year, month, day), checked (years 1970 to 2099).
fn date(text: &str) -> Option<(i64, u32, u32)> {
    let mut parts = text.trim().split(['-', '/']);
    let y: i64 = parts.next()?.parse().ok()?;
    let m: u32 = parts.next()?.parse().ok()?;
    let d: u32 = parts.next()?.parse().ok()?;
    if parts.next().is_some()
        || !YEARS.contains(&y)
        || !(1..=12).contains(&m)
        || !(1..=31).contains(&d)
    {
        return None;
    }
    Some((y, m, d))
}

/// `HH:MM:SS[.fff]` as seconds of the day, checked.
fn time_of_day(text: &str) -> Option<f64> {
    let mut parts = text.trim().split(':');
    let h: u32 = parts.next()?.parse().ok()?;
    let m: u32 = parts.next()?.parse().ok()?;
    let s: f64 = parts.next()?.parse().ok()?;
    if parts.next().is_some() || h > 23 || m > 59 || !(0.0..61.0).contains(&s) {
        return None;
    }
    Some(f64::from(h) * 3600.0 + f64::from(m) * 60.0 + s)
}

/// A date field and a time-of-day field (as SBS-1 writes them: `2019/05/24`, `10:00:01.123`)
/// as Unix seconds, taken as UTC.
pub(crate) fn unix_seconds(date_field: &str, time_field: &str) -> Option<f64> {
    let (y, m, d) = date(date_field)?;
    Some(days_from_civil(y, m, d) as f64 * 86_400.0 + time_of_day(time_field)?)
}

/// `--start-time`: Unix seconds (`1557138000.5`) or an ISO 8601 UTC time
/// (`2019-05-06T10:20:00Z`, `2019-05-06 10:20:00.5`; a trailing `Z` is optional, other offsets
/// are refused).
pub fn parse_start_time(text: &str) -> Result<f64, String> {
    let text = text.trim();
    if let Ok(s) = text.parse::<f64>() {
        if s.is_finite() {
            return Ok(s);
        }
    }
    let body = text.strip_suffix('Z').unwrap_or(text);
    let (d, t) = body.split_once(['T', ' ']).ok_or_else(|| {
        format!(
            "'{}' is neither Unix seconds nor YYYY-MM-DDTHH:MM:SS[Z]",
            crate::byte_lines::quote(text)
        )
    })?;
    unix_seconds(d, t).ok_or_else(|| {
        format!(
            "'{}' is not a valid UTC time (YYYY-MM-DDTHH:MM:SS[.fff][Z], no offsets)",
            crate::byte_lines::quote(text)
        )
    })
}

/// A time field of a recorded table: Unix seconds, or an ISO 8601 time
/// (`2023-01-01T00:00:06`, `2022-07-01 12:00:00.5+00:00`, `…Z`) taken as UTC unless it carries
/// an offset `±HH:MM` or `±HHMM`, which is applied. `None` when it is neither.
pub(crate) fn parse_timestamp(text: &str) -> Option<f64> {
    let text = text.trim();
    if let Ok(s) = text.parse::<f64>() {
        return s.is_finite().then_some(s);
    }
    let (d, rest) = text.split_once(['T', ' '])?;
    let (time, offset) = match rest.strip_suffix('Z') {
        Some(t) => (t, 0.0),
        None => match rest.rfind(['+', '-']) {
            Some(i) => {
                let (t, off) = rest.split_at(i);
                let sign = if off.starts_with('-') { -1.0 } else { 1.0 };
                let digits: String = off[1..].chars().filter(|c| *c != ':').collect();
                if digits.len() != 4 || !digits.chars().all(|c| c.is_ascii_digit()) {
                    return None;
                }
                let h: f64 = digits[..2].parse().ok()?;
                let m: f64 = digits[2..].parse().ok()?;
                if h > 23.0 || m > 59.0 {
                    return None;
                }
                (t, sign * (h * 3600.0 + m * 60.0))
            }
            None => (rest, 0.0),
        },
    };
    Some(unix_seconds(d, time)? - offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_instants() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        // `date -u -d 2016-03-14T22:20:00Z +%s` = 1457994000.
        assert_eq!(
            parse_start_time("2016-03-14T22:20:00Z").unwrap(),
            1_457_994_000.0
        );
        assert_eq!(
            unix_seconds("2016/03/14", "22:20:00.250"),
            Some(1_457_994_000.25)
        );
        assert_eq!(parse_start_time("1457994000.5").unwrap(), 1_457_994_000.5);
        assert!(parse_start_time("2016-13-01T00:00:00").is_err());
        assert!(parse_start_time("2016-03-14T22:20:00+01:00").is_err());
        assert_eq!(
            parse_timestamp("2016-03-14T22:20:00"),
            Some(1_457_994_000.0)
        );
        assert_eq!(
            parse_timestamp("2016-03-14 23:20:00+01:00"),
            Some(1_457_994_000.0)
        );
        assert_eq!(
            parse_timestamp("2016-03-14 21:50:00.5-0030"),
            Some(1_457_994_000.5)
        );
        assert_eq!(parse_timestamp("1457994000"), Some(1_457_994_000.0));
        assert_eq!(parse_timestamp("2016-03-14T22:20:00+1:00"), None);
        assert_eq!(parse_timestamp("yesterday"), None);
    }
}
