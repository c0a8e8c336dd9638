//! A firmware's whole life for one vehicle: found (or an error naming the build command),
//! booted in a fresh folder, configured over its CLI (the world's lines, then `diff all` kept
//! and `save`, which restarts it), booted again on that configuration, held at rest through its
//! boot time, then flown one gyro cycle per exchange on the firmware's clock — the simulation's.

use super::link::{Link, LinkError, msp_reply, msp_request};
use super::packet::{FdmState, GeoOrigin, RC_CHANNELS};
use super::pilot::Sticks;
use super::spec::{BetaflightSpec, DEFAULT_FIRMWARE, FIRMWARE_ENV};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The firmware's gyro and PID period with the stock SITL build (8 kHz), s.
pub const GYRO_PERIOD_S: f64 = 125e-6;

/// Sea-level standard pressure, Pa.
const P0_PA: f64 = 101_325.0;

/// The barometric pressure at `altitude_m` above sea level (ISA troposphere), Pa.
pub fn isa_pressure_pa(altitude_m: f64) -> f64 {
    P0_PA * (1.0 - 2.25577e-5 * altitude_m).powf(5.25588)
}

/// The firmware binary a spec names (relative to `world_dir`), else the environment's, else the
/// default.
pub fn firmware_path(spec: &BetaflightSpec, world_dir: &Path) -> PathBuf {
    match (&spec.firmware, std::env::var_os(FIRMWARE_ENV)) {
        (Some(p), _) => world_dir.join(p),
        (None, Some(p)) => PathBuf::from(p),
        (None, None) => PathBuf::from(DEFAULT_FIRMWARE),
    }
}

/// The CLI lines of a spec: its file's (without comments and blank lines), then its own.
pub fn cli_lines(spec: &BetaflightSpec, world_dir: &Path) -> Result<Vec<String>, LinkError> {
    let mut lines = Vec::new();
    if let Some(f) = &spec.config {
        let path = world_dir.join(f);
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        for l in text.lines() {
            let l = l.trim();
            if !l.is_empty() && !l.starts_with('#') {
                lines.push(l.to_string());
            }
        }
    }
    lines.extend(spec.cli.iter().cloned());
    Ok(lines)
}

/// What a firmware is started with.
#[derive(Debug, Clone, Copy)]
pub struct SessionStart<'a> {
    /// The SITL binary.
    pub binary: &'a Path,
    /// The folder it runs in (its `eeprom.bin`, `firmware.log`).
    pub dir: &'a Path,
    /// CLI lines applied at start.
    pub lines: &'a [String],
    /// Where the world's origin lies.
    pub origin: GeoOrigin,
    /// How long one answer may take (wall clock).
    pub timeout: Duration,
    /// Firmware time held at rest before the flight, s.
    pub boot_s: f64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// The sticks while it boots.
    pub preflight: &'a Sticks,
}

/// The firmware of one vehicle, running.
pub struct Session {
    link: Link,
    /// The firmware's time at the flight's t = 0, s.
    clock_offset_s: f64,
    /// `diff all` after the configuration.
    pub diff_all: String,
    /// The firmware's version line (`version` in the CLI).
    pub version: String,
    serial: Vec<u8>,
    channels: [u16; RC_CHANNELS],
}

/// The text the CLI prints after each command: a new prompt.
const PROMPT: &[u8] = b"\r\n# ";

impl Session {
    /// Boots, configures and boots again the firmware of `start` (its folder emptied of an
    /// earlier `eeprom.bin`), with its lines applied over the CLI; then holds the vehicle at
    /// rest for its boot time with its preflight sticks.
    pub fn start(start: &SessionStart<'_>) -> Result<Self, LinkError> {
        let SessionStart {
            binary,
            dir,
            lines,
            origin,
            timeout,
            boot_s,
            gravity_m_s2,
            preflight,
        } = *start;
        if !binary.is_file() {
            return Err(format!(
                "no Betaflight SITL binary at {}: build it with `scripts/betaflight/build.sh` \
                 (or `dronecoil sitl build`), or name yours in `[vehicle.betaflight] firmware` \
                 or ${FIRMWARE_ENV}",
                binary.display()
            ));
        }
        // The firmware runs in `dir`: a relative path would be taken from there.
        let binary =
            &std::fs::canonicalize(binary).map_err(|e| format!("{}: {e}", binary.display()))?;
        let _ = std::fs::remove_file(dir.join("eeprom.bin"));
        let _ = std::fs::remove_file(dir.join("firmware.log"));
        // The boots and the CLI may take longer than one exchange of the flight.
        let flight_timeout = timeout;
        let timeout = timeout.max(Duration::from_secs(10));
        let rest = |t_s| FdmState::at_rest(t_s, gravity_m_s2, isa_pressure_pa(origin.altitude_m));
        let ch = preflight.channels_us();
        // First boot: the configuration. A firmware whose CLI does not answer is started
        // again (rarely, one boots without serving its UART1; a new process does).
        let configure = |link: &mut Link| -> Result<(String, String), LinkError> {
            let mut t = boot(link, &rest, &ch, timeout)?;
            let mut serial = Vec::new();
            let mut cli = |link: &mut Link,
                           cmd: &[u8],
                           t: &mut f64,
                           timeout: Duration|
             -> Result<String, LinkError> {
                serial.clear();
                link.write_serial(cmd)?;
                let t0 = Instant::now();
                loop {
                    link.exchange(&rest(*t), &ch)?;
                    *t += GYRO_PERIOD_S;
                    link.read_serial(&mut serial);
                    if serial.windows(PROMPT.len()).any(|w| w == PROMPT) {
                        return Ok(String::from_utf8_lossy(&serial).into_owned());
                    }
                    if t0.elapsed() > timeout {
                        return Err(format!(
                            "the CLI did not answer `{}` (it sent {:?}; firmware time {:.3} s)",
                            String::from_utf8_lossy(cmd).trim(),
                            String::from_utf8_lossy(&serial),
                            *t
                        ));
                    }
                }
            };
            // Into the CLI: `#` on the MSP port, sent again if the first is not taken (a port
            // that has just accepted the connection can miss it).
            let mut entered = Err(String::new());
            for _ in 0..4 {
                entered = cli(link, b"#", &mut t, Duration::from_millis(1500));
                if entered.is_ok() {
                    break;
                }
                // A connection the firmware's port does not serve: connect again.
                link.disconnect();
                link.connect()?;
            }
            entered?;
            for l in lines {
                let out = cli(link, format!("{l}\n").as_bytes(), &mut t, timeout)?;
                if let Some(err) = out.lines().find(|x| x.contains("###ERROR")) {
                    return Err(format!("CLI line `{l}`: {}", err.trim()));
                }
            }
            let version = cli(link, b"version\n", &mut t, timeout)?;
            let version = version
                .lines()
                .find(|l| l.starts_with("# Betaflight"))
                .unwrap_or("# Betaflight (unknown version)")
                .trim_start_matches("# ")
                .to_string();
            let diff = cli(link, b"diff all\n", &mut t, timeout)?;
            let diff = diff.replace('\r', "");
            let diff = diff
                .trim_start_matches("diff all\n")
                .trim_end_matches("\n# ")
                .to_string();
            link.write_serial(b"save\n")?;
            // It saves, then exits (the simulator's reset): keep it stepping until then.
            let t0 = Instant::now();
            while link.exited().is_none() {
                let _ = link.exchange(&rest(t), &ch);
                t += GYRO_PERIOD_S;
                if t0.elapsed() > timeout {
                    return Err("the firmware did not restart after `save`".into());
                }
            }
            Ok((diff, version))
        };
        let mut attempt = 0;
        let (diff_all, version) = loop {
            let mut link = Link::start(binary, dir, origin, timeout)?;
            match configure(&mut link) {
                Ok(done) => break done,
                Err(e) if attempt < 2 && retryable(&e) => {
                    attempt += 1;
                    drop(link);
                    let _ = std::fs::remove_file(dir.join("eeprom.bin"));
                }
                Err(e) => return Err(e),
            }
        };
        // Second boot: the flight, from a deterministic start.
        let mut attempt = 0;
        let (mut link, mut t) = loop {
            let mut link = Link::start(binary, dir, origin, timeout)?;
            match boot(&mut link, &rest, &ch, timeout) {
                Ok(t) => break (link, t),
                Err(e) if attempt < 2 && retryable(&e) => attempt += 1,
                Err(e) => return Err(e),
            }
        };
        link.set_timeout(flight_timeout);
        // UART1 is left free (for Betaflight Configurator; `msp_send` takes it when asked).
        link.disconnect();
        let end = t + boot_s;
        while t < end {
            link.exchange(&rest(t), &ch)?;
            t += GYRO_PERIOD_S;
        }
        Ok(Self {
            link,
            clock_offset_s: t,
            diff_all,
            version,
            serial: Vec::new(),
            channels: ch,
        })
    }

    /// One gyro cycle: the state at flight time `state.t_s` and the sticks in, the four motor
    /// outputs (Betaflight's order, 0–1) out.
    pub fn exchange(&mut self, state: &FdmState, sticks: &Sticks) -> Result<[f64; 4], LinkError> {
        self.channels = sticks.channels_us();
        let mut s = *state;
        s.t_s += self.clock_offset_s;
        self.link.exchange(&s, &self.channels)
    }

    /// Sends an MSP request for `command` (answered over the next exchanges).
    pub fn msp_send(&mut self, command: u8) -> Result<(), LinkError> {
        self.serial.clear();
        if !self.link.connected() {
            self.link.connect()?;
        }
        self.link.write_serial(&msp_request(command))
    }

    /// The payload of the reply to `command`, once it has come.
    pub fn msp_poll(&mut self, command: u8) -> Option<Vec<u8>> {
        self.link.read_serial(&mut self.serial);
        msp_reply(&self.serial, command)
    }

    /// The folder the firmware runs in.
    pub fn dir(&self) -> &Path {
        &self.link.dir
    }
}

/// Whether a boot that failed so is started again (rarely, a firmware boots without serving its
/// UART1; a new process does).
fn retryable(e: &str) -> bool {
    e.starts_with("the CLI did not answer `#`") || e.starts_with("the firmware's serial port")
}

/// Waits for the firmware's serial port (its init done), then starts the lockstep: the first
/// states are sent one by one until the firmware's first gyro cycle answers. Returns the next
/// state's time.
fn boot(
    link: &mut Link,
    rest: &dyn Fn(f64) -> FdmState,
    ch: &[u16; RC_CHANNELS],
    timeout: Duration,
) -> Result<f64, LinkError> {
    let t0 = Instant::now();
    loop {
        if link.connect().is_ok() {
            break;
        }
        if let Some(status) = link.exited() {
            return Err(format!(
                "the firmware exited ({status}) at start; its log: {}",
                link.dir.join("firmware.log").display()
            ));
        }
        let wait = timeout.min(Duration::from_secs(3));
        if t0.elapsed() > wait {
            return Err(format!(
                "the firmware's serial port did not open within {:.1} s",
                wait.as_secs_f64()
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let t = link.handshake(rest(0.0), ch, GYRO_PERIOD_S)?;
    Ok(t + GYRO_PERIOD_S)
}
