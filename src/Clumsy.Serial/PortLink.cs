using System.IO.Ports;

namespace Clumsy.Serial;

/// <summary>
/// Opens a serial port for the protocol: <see cref="SerialPort"/> sets it up (baud rate, 8N1, raw)
/// and, on Linux, the frames go through a descriptor of our own with plain <c>write</c>/<c>poll</c>
/// (<see cref="PosixTty"/>). System.IO.Ports on Unix hands every write to an I/O thread that looks
/// for work once a millisecond and has to be started first: a frame then left 1 – 20 ms after the
/// call on this VM, and the first write of a port could miss a 20 ms write timeout.
/// </summary>
internal static class PortLink
{
    /// <summary>Opens the port.</summary>
    /// <returns>The configured port (kept open for its settings) and the stream to talk through.</returns>
    public static (SerialPort Port, Stream Stream) Open(string portName, int baudRate, int writeTimeoutMs)
    {
        var port = new SerialPort(portName, baudRate, Parity.None, 8, StopBits.One)
        {
            Handshake = Handshake.None,
            ReadTimeout = SerialPort.InfiniteTimeout,
            WriteTimeout = writeTimeoutMs,
        };
        try
        {
            port.Open();
            Stream stream = PosixTty.IsSupported ? PosixTty.Open(portName, writeTimeoutMs) : port.BaseStream;
            return (port, stream);
        }
        catch
        {
            port.Dispose();
            throw;
        }
    }
}
