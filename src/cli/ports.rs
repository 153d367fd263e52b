//! `khepera ports`: list the serial ports the system knows.

use serialport::SerialPortType;

/// List serial ports (USB adapters, built-in UARTs). Ptys, such as the emulator's, are never
/// listed: use the path the emulator prints.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Prints one port a line: path, then what it is.
pub fn run(_args: Args) -> anyhow::Result<()> {
    let ports = serialport::available_ports()?;
    if ports.is_empty() {
        println!("no serial ports found (ptys such as the emulator's are not listed)");
    }
    for port in ports {
        let what = match port.port_type {
            SerialPortType::UsbPort(usb) => format!(
                "USB {:04x}:{:04x} {} {}",
                usb.vid,
                usb.pid,
                usb.manufacturer.unwrap_or_default(),
                usb.product.unwrap_or_default()
            ),
            SerialPortType::PciPort => "PCI".into(),
            SerialPortType::BluetoothPort => "Bluetooth".into(),
            SerialPortType::Unknown => "serial".into(),
        };
        println!("{}\t{}", port.port_name, what.trim_end());
    }
    Ok(())
}
