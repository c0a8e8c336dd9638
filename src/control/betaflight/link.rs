//! The firmware as a process: started from its binary in a working folder of its own (its
//! `eeprom.bin`), its UDP ports offset so that several can run on one machine, the lockstep
//! exchange (RC, then the state; the motors back, one packet each way per gyro cycle), its CLI
//! and MSP over the TCP port of UART1, and its end (killed when dropped).

use super::packet::{
    FDM_BYTES, FdmState, GeoOrigin, RC_BYTES, RC_CHANNELS, SERVO_BYTES, decode_servo, encode_fdm,
    encode_rc,
};
use std::io::{Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpStream, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The firmware's UDP port for motor outputs (it sends), state and RC (it listens), and the
/// TCP port of its UART1, before the offset.
const PORT_PWM: u16 = 9002;
const PORT_STATE: u16 = 9003;
const PORT_RC: u16 = 9004;
const PORT_UART1: u16 = 5761;

/// How long a read polls before it sleeps between polls.
const SPIN: Duration = Duration::from_millis(2);
/// How long one read waits in all.
const WAIT: Duration = Duration::from_millis(20);

/// A failure of the link, as text for the caller's error.
pub type LinkError = String;

/// A running firmware and its sockets.
pub struct Link {
    child: Child,
    motors: UdpSocket,
    out: UdpSocket,
    state_addr: SocketAddr,
    rc_addr: SocketAddr,
    tcp_port: u16,
    tcp: Option<TcpStream>,
    /// The UDP port the motors come back on (for messages).
    pub motor_port: u16,
    timeout: Duration,
    origin: GeoOrigin,
    fdm: [u8; FDM_BYTES],
    rc: [u8; RC_BYTES],
    last_rc: Option<[u16; RC_CHANNELS]>,
    servo: [u8; 64],
    /// The folder the firmware runs in (its `eeprom.bin` and `firmware.log`).
    pub dir: PathBuf,
}

/// Finds a port offset whose UDP and TCP ports are all free, starting from one derived from
/// the process id (so that parallel runs start apart).
fn free_offset() -> Result<(u16, UdpSocket), LinkError> {
    // Apart per process and per firmware started in it.
    static STARTS: std::sync::atomic::AtomicU16 = std::sync::atomic::AtomicU16::new(0);
    let k0 = STARTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let start = (std::process::id() % 97) as u16 * 40 + 10 * (k0 % 64);
    for k in 0..400u16 {
        let off = (start + 10 * k) % 4000 + 100;
        let Ok(motors) = UdpSocket::bind((Ipv4Addr::LOCALHOST, PORT_PWM + off)) else {
            continue;
        };
        let free_udp = [PORT_STATE, PORT_RC]
            .iter()
            .all(|p| UdpSocket::bind((Ipv4Addr::UNSPECIFIED, p + off)).is_ok());
        let free_tcp = (0..8).all(|u| {
            std::net::TcpListener::bind((Ipv4Addr::UNSPECIFIED, PORT_UART1 + u + off)).is_ok()
        });
        if free_udp && free_tcp {
            return Ok((off, motors));
        }
    }
    Err("no free set of UDP/TCP ports for the firmware".into())
}

impl Link {
    /// Starts `binary` in `dir` (created), answering within `timeout`.
    pub fn start(
        binary: &Path,
        dir: &Path,
        origin: GeoOrigin,
        timeout: Duration,
    ) -> Result<Self, LinkError> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let (off, motors) = free_offset()?;
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(dir.join("firmware.log"))
            .map_err(|e| format!("{}: {e}", dir.join("firmware.log").display()))?;
        let log2 = log.try_clone().map_err(|e| e.to_string())?;
        let child = Command::new(binary)
            .current_dir(dir)
            .env("SITL_PORT_OFFSET", off.to_string())
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log2)
            .spawn()
            .map_err(|e| format!("{}: cannot start: {e}", binary.display()))?;
        motors.set_nonblocking(true).map_err(|e| e.to_string())?;
        let out = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).map_err(|e| e.to_string())?;
        Ok(Self {
            child,
            motors,
            out,
            state_addr: SocketAddr::from((Ipv4Addr::LOCALHOST, PORT_STATE + off)),
            rc_addr: SocketAddr::from((Ipv4Addr::LOCALHOST, PORT_RC + off)),
            tcp_port: PORT_UART1 + off,
            tcp: None,
            motor_port: PORT_PWM + off,
            timeout,
            origin,
            fdm: [0; FDM_BYTES],
            rc: [0; RC_BYTES],
            last_rc: None,
            servo: [0; 64],
            dir: dir.to_path_buf(),
        })
    }

    /// How long one exchange may wait from now on.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Whether the process has ended (and its exit status).
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Sends the RC packet when the channels changed (the firmware holds the last one; the
    /// patched firmware reads it before the state that follows it), then the state.
    fn send(&mut self, state: &FdmState, rc_us: &[u16; RC_CHANNELS]) -> Result<(), LinkError> {
        let err = |e: std::io::Error| format!("UDP port {}: {e}", self.state_addr.port());
        if self.last_rc.as_ref() != Some(rc_us) {
            encode_rc(state.t_s, rc_us, &mut self.rc);
            self.out.send_to(&self.rc, self.rc_addr).map_err(err)?;
            self.last_rc = Some(*rc_us);
        }
        encode_fdm(state, &self.origin, &mut self.fdm);
        self.out.send_to(&self.fdm, self.state_addr).map_err(err)?;
        Ok(())
    }

    /// The next motor packet, if one comes within the socket's wait: polled (a firmware
    /// answers within tens of microseconds, and a blocking read's wake-up costs as much) for
    /// [`SPIN`], then every 50 µs up to [`WAIT`].
    fn receive(&mut self) -> Option<[f64; 4]> {
        let t0 = Instant::now();
        loop {
            match self.motors.recv(&mut self.servo) {
                Ok(n) if n == SERVO_BYTES => return decode_servo(&self.servo[..n]),
                Ok(_) => return None,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    let waited = t0.elapsed();
                    if waited > WAIT {
                        return None;
                    }
                    if waited < SPIN {
                        std::hint::spin_loop();
                    } else {
                        std::thread::sleep(Duration::from_micros(50));
                    }
                }
                Err(_) => return None,
            }
        }
    }

    /// One lockstep exchange: the RC and the state sent, the firmware's four motor outputs
    /// (Betaflight's order) back; an error when nothing comes within the timeout.
    pub fn exchange(
        &mut self,
        state: &FdmState,
        rc_us: &[u16; RC_CHANNELS],
    ) -> Result<[f64; 4], LinkError> {
        self.send(state, rc_us)?;
        let t0 = Instant::now();
        loop {
            if let Some(m) = self.receive() {
                return Ok(m);
            }
            if let Some(status) = self.exited() {
                return Err(format!(
                    "the firmware exited ({status}) without answering on UDP port {}; its log: {}",
                    self.motor_port,
                    self.dir.join("firmware.log").display()
                ));
            }
            if t0.elapsed() > self.timeout {
                return Err(format!(
                    "the firmware stopped answering: no motor packet on UDP port {} within {:.1} s",
                    self.motor_port,
                    self.timeout.as_secs_f64()
                ));
            }
        }
    }

    /// Boots the lockstep: sends successive states from `state` (its time advanced by `dt_s`
    /// each time) until the firmware's first answer (it loses what it gets before its sockets
    /// are up); returns the state's time then.
    pub fn handshake(
        &mut self,
        mut state: FdmState,
        rc_us: &[u16; RC_CHANNELS],
        dt_s: f64,
    ) -> Result<f64, LinkError> {
        let t0 = Instant::now();
        loop {
            self.send(&state, rc_us)?;
            // Up to 0.2 s for this state's answer (its init is done: only its first gyro
            // cycle may not be due yet), so that no late answer is taken for the next state's.
            for _ in 0..10 {
                if self.receive().is_some() {
                    return Ok(state.t_s);
                }
            }
            if let Some(status) = self.exited() {
                return Err(format!(
                    "the firmware exited ({status}) at start; its log: {}",
                    self.dir.join("firmware.log").display()
                ));
            }
            if t0.elapsed() > self.timeout {
                return Err(format!(
                    "the firmware did not answer on UDP port {} within {:.1} s of its start",
                    self.motor_port,
                    self.timeout.as_secs_f64()
                ));
            }
            state.t_s += dt_s;
        }
    }

    /// Opens the TCP connection to UART1 (MSP, and the CLI after `#`).
    pub fn connect(&mut self) -> Result<(), LinkError> {
        let s = TcpStream::connect((Ipv4Addr::LOCALHOST, self.tcp_port))
            .map_err(|e| format!("TCP port {}: {e}", self.tcp_port))?;
        s.set_nonblocking(true).map_err(|e| e.to_string())?;
        s.set_nodelay(true).map_err(|e| e.to_string())?;
        self.tcp = Some(s);
        Ok(())
    }

    /// Whether UART1 is connected.
    pub fn connected(&self) -> bool {
        self.tcp.is_some()
    }

    /// Closes the connection to UART1 (ours first: see [`Drop`]).
    pub fn disconnect(&mut self) {
        if let Some(s) = self.tcp.take() {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }

    /// Writes `bytes` to UART1.
    pub fn write_serial(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let port = self.tcp_port;
        let s = self.tcp.as_mut().ok_or("UART1 is not connected")?;
        s.write_all(bytes)
            .map_err(|e| format!("TCP port {port}: {e}"))
    }

    /// Appends what UART1 has sent to `buf` (nothing blocks).
    pub fn read_serial(&mut self, buf: &mut Vec<u8>) {
        let mut chunk = [0u8; 4096];
        if let Some(s) = self.tcp.as_mut() {
            while let Ok(n) = s.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                buf.extend_from_slice(&chunk[..n]);
            }
        }
    }

    /// Waits up to the timeout for the process to end (after `save` or `exit` in the CLI).
    pub fn wait_exit(&mut self) -> Result<(), LinkError> {
        let t0 = Instant::now();
        while t0.elapsed() < self.timeout {
            if self.exited().is_some() {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Err("the firmware did not restart after `save`".into())
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        // Our end of UART1 closes first, so that the firmware's port is left without a
        // TIME_WAIT (its server binds without SO_REUSEADDR: a later firmware could not).
        if self.tcp.is_some() {
            self.disconnect();
            std::thread::sleep(Duration::from_millis(2));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An MSP v1 request for `command` with no payload.
pub fn msp_request(command: u8) -> [u8; 6] {
    [b'$', b'M', b'<', 0, command, command]
}

/// The payload of the first complete MSP v1 reply to `command` in `buf`, if there is one.
pub fn msp_reply(buf: &[u8], command: u8) -> Option<Vec<u8>> {
    let mut i = 0;
    while i + 6 <= buf.len() {
        if &buf[i..i + 3] == b"$M>" {
            let len = buf[i + 3] as usize;
            if i + 6 + len > buf.len() {
                return None;
            }
            let cmd = buf[i + 4];
            let payload = &buf[i + 5..i + 5 + len];
            let sum = payload.iter().fold(len as u8 ^ cmd, |a, b| a ^ b);
            if cmd == command && sum == buf[i + 5 + len] {
                return Some(payload.to_vec());
            }
            i += 6 + len;
        } else {
            i += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn msp_replies_are_found_and_checked() {
        // MSP_API_VERSION's reply as the firmware sends it: $M> len=3 cmd=1, payload, checksum.
        let payload = [0u8, 1, 47];
        let sum = payload.iter().fold(3u8 ^ 1, |a, b| a ^ b);
        let mut buf = b"noise$M>".to_vec();
        buf.extend_from_slice(&[3, 1]);
        buf.extend_from_slice(&payload);
        buf.push(sum);
        assert_eq!(msp_reply(&buf, 1), Some(payload.to_vec()));
        assert_eq!(msp_reply(&buf, 2), None);
        let n = buf.len();
        buf[n - 1] ^= 0xff;
        assert_eq!(msp_reply(&buf, 1), None);
        assert_eq!(msp_request(108), [b'$', b'M', b'<', 0, 108, 108]);
    }
}
