using System.Globalization;
using System.IO.Ports;
using System.Text;

namespace Clumsy.Serial;

/// <summary>
/// An <see cref="ClumsyCore.IDriveOutput"/> that sends a drive's commands to a motor controller on a
/// serial port, one line of the protocol in <c>docs/serial-protocol.md</c> per call: a set-point
/// <c>S</c> for <see cref="Command"/>, <c>Z</c> for <see cref="Zero"/>, <c>K</c> for
/// <see cref="KeepAlive"/>. Attach it with <see cref="ClumsyCore.DObject.AttachOutput"/>.
/// </summary>
/// <remarks>
/// <para><b>The tick.</b> Each call writes its line synchronously, on the caller's thread, and
/// returns when the line has been handed to the port (or fails): for a command pushed by a
/// movement, that is within the movement's control cycle. A write that does not finish within
/// <see cref="SerialMotorControllerOptions.WriteTimeout"/> throws <see cref="TimeoutException"/>, so
/// the DriveTask faults (from <see cref="Command"/>, <see cref="KeepAlive"/>) or the stop reports the
/// zeroing failure (from <see cref="Zero"/>). A line cut short by a failed write cannot be taken
/// for a frame: its checksum fails, and the next line starts with a fresh <c>\n</c>.</para>
/// <para><b>The controller's timeout.</b> What stops the motor when this process hangs, dies or
/// stops ticking is the controller's own timeout (default 100 ms): it stops the motor when no valid
/// frame arrives for that long. <see cref="KeepAlive"/> keeps it from firing while a DriveTask
/// runs; it sends a <c>K</c> only when no other frame went out since the previous keep-alive, as
/// any valid frame proves the host alive.</para>
/// <para><b>Threads.</b> Every public member may be called from any thread. The calls are
/// serialised on one lock: each line goes out whole and in order, and numbers its sequence in that
/// order. A call holds the lock for one write, at most <see cref="SerialMotorControllerOptions.WriteTimeout"/>.
/// With <see cref="SerialMotorControllerOptions.ReadReplies"/>, a background thread reads the
/// controller's replies; the counters are read without a lock.</para>
/// <para><b>Dispose</b> sends a last <c>Z</c> (a failure is ignored: the controller's timeout then
/// stops the motor) and closes the port. After it, <see cref="Zero"/> does nothing (the motor was
/// zeroed and the link is closed) and the other calls throw <see cref="ObjectDisposedException"/>,
/// so a pilot disposed after its controller still stops cleanly.</para>
/// </remarks>
public sealed class SerialMotorController : ClumsyCore.IDriveOutput, IDisposable
{
    private readonly Lock _lock = new();
    private readonly SerialPort? _port;
    private readonly Stream _stream;
    private readonly bool _ownsStream;
    private readonly TimeSpan _writeTimeout;
    private readonly Thread? _replyReader;
    private readonly byte[] _buffer = new byte[MotorProtocol.MaxLineLength + 2];

    /// <summary>The next sequence number. Under <see cref="_lock"/>.</summary>
    private int _sequence;

    /// <summary>Whether a frame went out since the last keep-alive. Under <see cref="_lock"/>.</summary>
    private bool _sentSinceKeepAlive;

    /// <summary>Whether the last write failed, so the next line must start with '\n'. Under <see cref="_lock"/>.</summary>
    private bool _resync;

    private volatile bool _disposed;
    private long _framesSent;
    private long _keepAlivesSent;
    private long _acks;
    private long _errors;
    private long _controllerStops;
    private int _lastSequence = -1;
    private string? _lastError;

    /// <summary>Opens <paramref name="portName"/> (8 data bits, no parity, one stop bit, no handshake).</summary>
    /// <param name="portName">The port: <c>/dev/ttyUSB0</c>, <c>COM3</c>, or a pseudo-terminal.</param>
    /// <param name="baudRate">The baud rate (default 115,200; see the protocol's bandwidth budget).</param>
    /// <param name="options">Settings; null for the defaults.</param>
    /// <exception cref="ArgumentException"><paramref name="portName"/> is empty.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="baudRate"/> is not positive, or an option is out of range.</exception>
    /// <exception cref="IOException">The port could not be opened, or the <c>T</c> frame could not be written.</exception>
    /// <exception cref="UnauthorizedAccessException">Access to the port is denied.</exception>
    public SerialMotorController(string portName, int baudRate = 115_200, SerialMotorControllerOptions? options = null)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(portName);
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(baudRate);
        options ??= new SerialMotorControllerOptions();
        _writeTimeout = CheckOptions(options);
        Name = portName;
        try
        {
            (_port, _stream) = PortLink.Open(portName, baudRate, (int)Math.Ceiling(_writeTimeout.TotalMilliseconds));
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException or InvalidOperationException or ArgumentException)
        {
            throw new IOException($"Motor controller on '{portName}': could not open the port at {baudRate} baud: {ex.Message}", ex);
        }

        _ownsStream = true;
        _replyReader = Start(options);
    }

    /// <summary>Talks the protocol over <paramref name="stream"/> (a test's pipe, a socket, a port opened elsewhere).</summary>
    /// <param name="stream">The link: written, and read for replies when <see cref="SerialMotorControllerOptions.ReadReplies"/> is set.</param>
    /// <param name="options">Settings; null for the defaults.</param>
    /// <param name="leaveOpen">Whether <see cref="Dispose"/> leaves the stream open.</param>
    /// <remarks>The write timeout is enforced only if the stream supports one (<see cref="Stream.CanTimeout"/>).</remarks>
    /// <exception cref="ArgumentNullException"><paramref name="stream"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="stream"/> cannot be written.</exception>
    /// <exception cref="ArgumentOutOfRangeException">An option is out of range.</exception>
    /// <exception cref="IOException">The <c>T</c> frame could not be written.</exception>
    public SerialMotorController(Stream stream, SerialMotorControllerOptions? options = null, bool leaveOpen = false)
    {
        ArgumentNullException.ThrowIfNull(stream);
        if (!stream.CanWrite)
        {
            throw new ArgumentException("The motor controller's stream must be writable.", nameof(stream));
        }

        options ??= new SerialMotorControllerOptions();
        _writeTimeout = CheckOptions(options);
        Name = stream.GetType().Name;
        _stream = stream;
        _ownsStream = !leaveOpen;
        if (stream.CanTimeout)
        {
            stream.WriteTimeout = (int)Math.Ceiling(_writeTimeout.TotalMilliseconds);
        }

        _replyReader = Start(options);
    }

    /// <summary>The port's name (or the stream's type), for messages.</summary>
    public string Name { get; }

    /// <summary>Frames written whole.</summary>
    public long FramesSent => Interlocked.Read(ref _framesSent);

    /// <summary>Keep-alive frames (<c>K</c>) written whole; a keep-alive that another frame made unneeded is not sent.</summary>
    public long KeepAlivesSent => Interlocked.Read(ref _keepAlivesSent);

    /// <summary>The sequence number of the last frame written whole, or -1.</summary>
    public int LastSequence => Volatile.Read(ref _lastSequence);

    /// <summary>Acknowledgements (<c>A</c>) read from the controller.</summary>
    public long AcksReceived => Interlocked.Read(ref _acks);

    /// <summary>Refusals (<c>E</c>) read from the controller, and lines from it that were not replies.</summary>
    public long ErrorsReceived => Interlocked.Read(ref _errors);

    /// <summary>Times the controller reported that it stopped the motor on its own (<c>X</c>, e.g. its timeout fired).</summary>
    public long ControllerStops => Interlocked.Read(ref _controllerStops);

    /// <summary>The last refusal or stop the controller reported, as its line, or null.</summary>
    public string? LastError => Volatile.Read(ref _lastError);

    /// <summary>Sends a set-point: <c>S seq speed angle</c>, in whole mm/s and milliradians (rounded).</summary>
    /// <param name="speed">Drive-wheel speed, mm/s; finite, at most <see cref="MotorProtocol.MaxSpeed"/> either way.</param>
    /// <param name="angle">Steering angle, rad; finite, at most <see cref="MotorProtocol.MaxAngleMrad"/> / 1000 either way.</param>
    /// <remarks>Synchronous on the caller's thread; serialised with the other calls (see the class remarks).</remarks>
    /// <exception cref="ArgumentOutOfRangeException">A value is NaN, infinite or out of range: refused, nothing is sent (the value is never clamped).</exception>
    /// <exception cref="TimeoutException">The write did not finish within the write timeout.</exception>
    /// <exception cref="IOException">The write failed.</exception>
    /// <exception cref="ObjectDisposedException">The controller has been disposed.</exception>
    public void Command(double speed, double angle)
    {
        if (!double.IsFinite(speed) || Math.Abs(speed) > MotorProtocol.MaxSpeed)
        {
            throw new ArgumentOutOfRangeException(nameof(speed), speed, $"Motor controller '{Name}': the speed must be a finite number of mm/s between -{MotorProtocol.MaxSpeed} and {MotorProtocol.MaxSpeed}; it is refused, not clamped.");
        }

        double mrad = angle * 1000;
        if (!double.IsFinite(angle) || Math.Abs(mrad) > MotorProtocol.MaxAngleMrad)
        {
            throw new ArgumentOutOfRangeException(nameof(angle), angle, $"Motor controller '{Name}': the steering angle must be a finite number of radians between -{MotorProtocol.MaxAngleMrad / 1000.0:0.000} and {MotorProtocol.MaxAngleMrad / 1000.0:0.000}; it is refused, not clamped.");
        }

        int v = (int)Math.Round(speed, MidpointRounding.AwayFromZero);
        int a = (int)Math.Round(mrad, MidpointRounding.AwayFromZero);
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            Send(new MotorFrame(MotorFrameKind.SetPoint, _sequence, v, a));
        }
    }

    /// <summary>Stops the motor: <c>Z seq</c>. After <see cref="Dispose"/>, does nothing (Dispose sent the last zero).</summary>
    /// <remarks>Synchronous on the caller's thread; serialised with the other calls (see the class remarks).</remarks>
    /// <exception cref="TimeoutException">The write did not finish within the write timeout.</exception>
    /// <exception cref="IOException">The write failed.</exception>
    public void Zero()
    {
        lock (_lock)
        {
            if (!_disposed)
            {
                Send(new MotorFrame(MotorFrameKind.Zero, _sequence));
            }
        }
    }

    /// <summary>Keeps the controller's timeout from firing: <c>K seq</c>, unless another frame went out since the previous keep-alive.</summary>
    /// <remarks>Synchronous on the caller's thread; serialised with the other calls (see the class remarks).</remarks>
    /// <exception cref="TimeoutException">The write did not finish within the write timeout.</exception>
    /// <exception cref="IOException">The write failed.</exception>
    /// <exception cref="ObjectDisposedException">The controller has been disposed.</exception>
    public void KeepAlive()
    {
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            if (_sentSinceKeepAlive)
            {
                _sentSinceKeepAlive = false;
                return;
            }

            Send(new MotorFrame(MotorFrameKind.KeepAlive, _sequence));
            Interlocked.Increment(ref _keepAlivesSent);
            _sentSinceKeepAlive = false;
        }
    }

    /// <summary>Sends a last <c>Z</c> and closes the port (and the stream, unless left open).</summary>
    /// <remarks>May be called from any thread, more than once. A failure to send the <c>Z</c> is ignored:
    /// the controller's own timeout stops the motor.</remarks>
    public void Dispose()
    {
        lock (_lock)
        {
            if (_disposed)
            {
                return;
            }

            try
            {
                Send(new MotorFrame(MotorFrameKind.Zero, _sequence));
            }
            catch (Exception ex) when (ex is IOException or TimeoutException or ObjectDisposedException or InvalidOperationException)
            {
                // The controller's timeout stops the motor.
            }

            _disposed = true;
        }

        if (_ownsStream)
        {
            _stream.Dispose();
            _port?.Dispose();
        }

        // The reader ends on the closed stream; a stream left open may keep it blocked (it is a background thread).
        _replyReader?.Join(TimeSpan.FromSeconds(1));
    }

    /// <inheritdoc/>
    public override string ToString() => $"SerialMotorController '{Name}'";

    private static TimeSpan CheckOptions(SerialMotorControllerOptions options)
    {
        if (options.WriteTimeout < TimeSpan.FromMilliseconds(1) || options.WriteTimeout > TimeSpan.FromSeconds(10))
        {
            throw new ArgumentOutOfRangeException(nameof(options), options.WriteTimeout, "SerialMotorControllerOptions.WriteTimeout must be between 1 ms and 10 s.");
        }

        if (options.ControllerTimeout is { } t
            && (t.TotalMilliseconds < MotorProtocol.MinTimeoutMs || t.TotalMilliseconds > MotorProtocol.MaxTimeoutMs || t.TotalMilliseconds != Math.Floor(t.TotalMilliseconds)))
        {
            throw new ArgumentOutOfRangeException(nameof(options), t, $"SerialMotorControllerOptions.ControllerTimeout must be a whole number of milliseconds between {MotorProtocol.MinTimeoutMs} and {MotorProtocol.MaxTimeoutMs}.");
        }

        return options.WriteTimeout;
    }

    private Thread? Start(SerialMotorControllerOptions options)
    {
        Thread? reader = null;
        if (options.ReadReplies && _stream.CanRead)
        {
            reader = new Thread(ReadReplies) { IsBackground = true, Name = $"{Name}.replies" };
            reader.Start();
        }

        if (options.ControllerTimeout is { } t)
        {
            try
            {
                lock (_lock)
                {
                    Send(new MotorFrame(MotorFrameKind.SetTimeout, _sequence, TimeoutMs: (int)t.TotalMilliseconds));
                }
            }
            catch (Exception)
            {
                Dispose();
                throw;
            }
        }

        return reader;
    }

    /// <summary>Writes one frame whole. Under <see cref="_lock"/>.</summary>
    private void Send(MotorFrame frame)
    {
        string line = MotorProtocol.Format(frame);
        int n = 0;
        if (_resync)
        {
            _buffer[n++] = (byte)'\n';
        }

        n += Encoding.ASCII.GetBytes(line, 0, line.Length, _buffer, n);
        try
        {
            _stream.Write(_buffer, 0, n);
            _stream.Flush();
        }
        catch (Exception ex) when (ex is TimeoutException or IOException or InvalidOperationException)
        {
            _resync = true;
            string what = $"Motor controller '{Name}': writing '{line.TrimEnd('\n')}'";
            if (ex is TimeoutException or IOException { InnerException: TimeoutException })
            {
                throw new TimeoutException($"{what} did not finish within {_writeTimeout.TotalMilliseconds:0.#} ms.", ex);
            }

            throw new IOException($"{what} failed: {ex.Message}", ex);
        }

        _resync = false;
        _sentSinceKeepAlive = true;
        Volatile.Write(ref _lastSequence, frame.Sequence);
        _sequence = frame.Sequence == MotorProtocol.MaxSequence ? 0 : frame.Sequence + 1;
        Interlocked.Increment(ref _framesSent);
    }

    private void ReadReplies()
    {
        var reader = new LineReader(_stream, MotorProtocol.MaxLineLength);
        try
        {
            while (!_disposed && reader.TryReadLine(out string line, out bool tooLong))
            {
                if (line.Length == 0 && !tooLong)
                {
                    continue;
                }

                if (!tooLong && MotorProtocol.TryParseReply(line, out char kind, out _, out _))
                {
                    switch (kind)
                    {
                        case 'A':
                            Interlocked.Increment(ref _acks);
                            continue;
                        case 'X':
                            Interlocked.Increment(ref _controllerStops);
                            Volatile.Write(ref _lastError, line);
                            continue;
                    }
                }

                Interlocked.Increment(ref _errors);
                Volatile.Write(ref _lastError, tooLong ? string.Create(CultureInfo.InvariantCulture, $"(a line longer than {MotorProtocol.MaxLineLength} bytes)") : line);
            }
        }
        catch (Exception ex) when (ex is IOException or ObjectDisposedException or InvalidOperationException or OperationCanceledException)
        {
            // The link closed: nothing more to read.
        }
    }
}
