using System.Diagnostics;
using System.IO.Ports;
using System.Text;

namespace Clumsy.Serial;

/// <summary>
/// A simulated motor controller for tests: it reads the line protocol of <c>docs/serial-protocol.md</c>
/// from a serial port or a stream, keeps the motor's state, answers every line, and enforces the
/// controller timeout on its own clock — the behaviour a real controller must have.
/// </summary>
/// <remarks>
/// <para><b>Behaviour.</b> A valid <c>S</c> sets speed and angle (and ends a timeout stop); <c>Z</c>
/// sets both to 0; <c>K</c> only proves the host alive; <c>T</c> sets the timeout. Every valid frame
/// restarts the timeout; when none arrives for <see cref="SimulatedMotorState.Timeout"/>, the speed
/// becomes 0 (the angle is held) and stays 0 until the next <c>S</c>, whatever <c>K</c> frames come
/// in between. A malformed, bad-checksum, out-of-range or over-long line is ignored, counted and
/// answered with an <c>E</c> line; it does not restart the timeout. The timeout is armed by the
/// first valid frame and runs on real time (<see cref="Stopwatch"/>) on a thread of its own, so it
/// fires whether the link is silent, sends garbage or has closed.</para>
/// <para><b>Threads.</b> Every public member may be called from any thread. A reader thread parses
/// the lines and a timer thread enforces the timeout; <see cref="State"/> is a consistent snapshot.
/// <see cref="LineReceived"/> and <see cref="MotorStopped"/> are raised on those threads, after the
/// state changed and the reply went out, outside any lock; keep handlers short, and an exception
/// from a handler is caught and ignored (the device keeps running).</para>
/// </remarks>
public sealed class SimulatedMotorController : IDisposable
{
    /// <summary>Guards the state; monitored for waits.</summary>
    private readonly object _lock = new();
    private readonly Lock _writeLock = new();
    private readonly SerialPort? _port;
    private readonly Stream _stream;
    private readonly bool _ownsStream;
    private readonly bool _sendReplies;
    private readonly Thread _reader;
    private readonly Thread _timer;

    /// <summary>The state. Under <see cref="_lock"/>.</summary>
    private SimulatedMotorState _state;

    private volatile bool _disposed;
    private long _repliesDropped;

    /// <summary>Opens <paramref name="portName"/> (8 data bits, no parity, one stop bit) and starts reading.</summary>
    /// <param name="portName">The port, e.g. one end of a pseudo-terminal pair.</param>
    /// <param name="baudRate">The baud rate.</param>
    /// <param name="options">Settings; null for the defaults.</param>
    /// <exception cref="ArgumentException"><paramref name="portName"/> is empty.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="baudRate"/> is not positive, or an option is out of range.</exception>
    /// <exception cref="IOException">The port could not be opened.</exception>
    public SimulatedMotorController(string portName, int baudRate = 115_200, SimulatedMotorControllerOptions? options = null)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(portName);
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(baudRate);
        options ??= new SimulatedMotorControllerOptions();
        CheckOptions(options);
        try
        {
            (_port, _stream) = PortLink.Open(portName, baudRate, (int)Math.Ceiling(options.ReplyWriteTimeout.TotalMilliseconds));
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException or InvalidOperationException or ArgumentException)
        {
            throw new IOException($"Simulated motor controller on '{portName}': could not open the port: {ex.Message}", ex);
        }

        Name = portName;
        _ownsStream = true;
        _sendReplies = options.SendReplies;
        (_reader, _timer) = Start(options);
    }

    /// <summary>Reads the protocol from <paramref name="stream"/> and writes its replies to it.</summary>
    /// <param name="stream">The link; readable, and writable when replies are sent.</param>
    /// <param name="options">Settings; null for the defaults.</param>
    /// <param name="leaveOpen">Whether <see cref="Dispose"/> leaves the stream open (a reader blocked on it then stays blocked until it closes).</param>
    /// <exception cref="ArgumentNullException"><paramref name="stream"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="stream"/> cannot be read.</exception>
    /// <exception cref="ArgumentOutOfRangeException">An option is out of range.</exception>
    public SimulatedMotorController(Stream stream, SimulatedMotorControllerOptions? options = null, bool leaveOpen = false)
    {
        ArgumentNullException.ThrowIfNull(stream);
        if (!stream.CanRead)
        {
            throw new ArgumentException("The simulated motor controller's stream must be readable.", nameof(stream));
        }

        options ??= new SimulatedMotorControllerOptions();
        CheckOptions(options);
        Name = stream.GetType().Name;
        _stream = stream;
        _ownsStream = !leaveOpen;
        _sendReplies = options.SendReplies && stream.CanWrite;
        if (stream.CanTimeout && _sendReplies)
        {
            stream.WriteTimeout = (int)Math.Ceiling(options.ReplyWriteTimeout.TotalMilliseconds);
        }

        (_reader, _timer) = Start(options);
    }

    /// <summary>
    /// A line was read: a valid frame or a refused one. Raised on the reader thread after the state
    /// changed and the reply was sent.
    /// </summary>
    public event EventHandler<MotorLineEventArgs>? LineReceived;

    /// <summary>
    /// The motor stopped: its speed became 0 from non-zero, by a set-point, a zero or the timeout
    /// (<see cref="SimulatedMotorState.StopCause"/>). Raised on the thread that stopped it.
    /// </summary>
    public event EventHandler<MotorStoppedEventArgs>? MotorStopped;

    /// <summary>The port's name (or the stream's type), for messages.</summary>
    public string Name { get; }

    /// <summary>The motor and the link now, read together.</summary>
    public SimulatedMotorState State
    {
        get
        {
            lock (_lock)
            {
                return _state;
            }
        }
    }

    /// <summary>Replies that could not be written (the host did not read them in time, or the link closed).</summary>
    public long RepliesDropped => Interlocked.Read(ref _repliesDropped);

    /// <summary>Waits until <paramref name="condition"/> holds for the state, or the time is up.</summary>
    /// <param name="condition">Tested on every change of state, under the controller's lock: keep it short, and do not call this controller from it.</param>
    /// <param name="timeout">How long to wait at most.</param>
    /// <returns>Whether the condition held.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="condition"/> is null.</exception>
    public bool WaitUntil(Func<SimulatedMotorState, bool> condition, TimeSpan timeout)
    {
        ArgumentNullException.ThrowIfNull(condition);
        long end = Stopwatch.GetTimestamp() + (long)(timeout.TotalSeconds * Stopwatch.Frequency);
        lock (_lock)
        {
            while (!condition(_state))
            {
                long left = end - Stopwatch.GetTimestamp();
                if (left <= 0 || _disposed)
                {
                    return condition(_state);
                }

                Monitor.Wait(_lock, TimeSpan.FromSeconds((double)left / Stopwatch.Frequency));
            }

            return true;
        }
    }

    /// <summary>Waits until the timeout has stopped the motor.</summary>
    /// <param name="timeout">How long to wait at most.</param>
    /// <returns>Whether it stopped by timeout within the time.</returns>
    public bool WaitForTimeoutStop(TimeSpan timeout) => WaitUntil(static s => s.StoppedByTimeout, timeout);

    /// <summary>Stops reading and closes the port (and the stream, unless left open).</summary>
    /// <remarks>May be called from any thread, more than once; waits up to a second for each of its threads.</remarks>
    public void Dispose()
    {
        lock (_lock)
        {
            if (_disposed)
            {
                return;
            }

            _disposed = true;
            Monitor.PulseAll(_lock);
        }

        if (_ownsStream)
        {
            _stream.Dispose();
            _port?.Dispose();
        }

        _timer.Join(TimeSpan.FromSeconds(1));
        _reader.Join(TimeSpan.FromSeconds(1));
    }

    /// <inheritdoc/>
    public override string ToString() => $"SimulatedMotorController '{Name}'";

    private static void CheckOptions(SimulatedMotorControllerOptions options)
    {
        if (options.Timeout.TotalMilliseconds < MotorProtocol.MinTimeoutMs || options.Timeout.TotalMilliseconds > MotorProtocol.MaxTimeoutMs)
        {
            throw new ArgumentOutOfRangeException(nameof(options), options.Timeout, $"SimulatedMotorControllerOptions.Timeout must be between {MotorProtocol.MinTimeoutMs} ms and {MotorProtocol.MaxTimeoutMs} ms.");
        }

        if (options.ReplyWriteTimeout < TimeSpan.FromMilliseconds(1) || options.ReplyWriteTimeout > TimeSpan.FromSeconds(10))
        {
            throw new ArgumentOutOfRangeException(nameof(options), options.ReplyWriteTimeout, "SimulatedMotorControllerOptions.ReplyWriteTimeout must be between 1 ms and 10 s.");
        }
    }

    private (Thread Reader, Thread Timer) Start(SimulatedMotorControllerOptions options)
    {
        _state = new SimulatedMotorState(0, 0, options.Timeout, 0, -1, false, MotorStopCause.None, 0, 0, 0, null, 0, false);
        var timer = new Thread(TimerMain) { IsBackground = true, Name = $"{Name}.timeout" };
        var reader = new Thread(ReaderMain) { IsBackground = true, Name = $"{Name}.reader" };
        timer.Start();
        reader.Start();
        return (reader, timer);
    }

    private void ReaderMain()
    {
        var lines = new LineReader(_stream, MotorProtocol.MaxLineLength);
        try
        {
            while (!_disposed && lines.TryReadLine(out string line, out bool tooLong))
            {
                long now = Stopwatch.GetTimestamp();
                if (line.Length == 0 && !tooLong)
                {
                    continue; // an empty line (a resync after a cut-short write) is no frame and no error
                }

                OnLine(now, line, tooLong);
            }
        }
        catch (Exception ex) when (ex is IOException or ObjectDisposedException or InvalidOperationException or OperationCanceledException)
        {
            // The link closed or failed: the timeout still stops the motor.
        }

        lock (_lock)
        {
            _state = _state with { LinkClosed = true };
            Monitor.PulseAll(_lock);
        }
    }

    private void OnLine(long now, string line, bool tooLong)
    {
        MotorFrame frame = default;
        string? error = MotorProtocol.ErrorLength;
        int seq = -1;
        bool valid = !tooLong && MotorProtocol.TryParse(line, out frame, out error, out seq);
        SimulatedMotorState? stopped = null;
        lock (_lock)
        {
            SimulatedMotorState s = _state;
            if (!valid)
            {
                _state = s with { Errors = s.Errors + 1, LastError = error };
            }
            else
            {
                s = s with { Frames = s.Frames + 1, LastFrameTimestamp = now, LastSequence = frame.Sequence };
                switch (frame.Kind)
                {
                    case MotorFrameKind.SetPoint:
                        s = s with { Speed = frame.Speed, AngleMrad = frame.AngleMrad, StoppedByTimeout = false };
                        if (frame.Speed != 0)
                        {
                            s = s with { StopCause = MotorStopCause.None };
                        }
                        else if (_state.Speed != 0)
                        {
                            s = s with { StopCause = MotorStopCause.SetPoint, StoppedTimestamp = now };
                            stopped = s;
                        }

                        break;
                    case MotorFrameKind.Zero:
                        s = s with { Speed = 0, AngleMrad = 0 };
                        if (_state.Speed != 0)
                        {
                            s = s with { StopCause = MotorStopCause.Zero, StoppedTimestamp = now };
                            stopped = s;
                        }

                        break;
                    case MotorFrameKind.SetTimeout:
                        s = s with { Timeout = TimeSpan.FromMilliseconds(frame.TimeoutMs) };
                        break;
                }

                _state = s;
            }

            Monitor.PulseAll(_lock);
        }

        Reply(valid ? MotorProtocol.FormatAck(frame.Sequence) : MotorProtocol.FormatError(seq, error ?? MotorProtocol.ErrorSyntax));
        Raise(LineReceived, new MotorLineEventArgs(now, line, valid ? frame : null, valid ? null : error));
        if (stopped is { } st)
        {
            Raise(MotorStopped, new MotorStoppedEventArgs(st));
        }
    }

    private void TimerMain()
    {
        while (true)
        {
            SimulatedMotorState stopped;
            lock (_lock)
            {
                if (_disposed)
                {
                    return;
                }

                SimulatedMotorState s = _state;
                if (s.LastFrameTimestamp == 0 || s.StoppedByTimeout)
                {
                    Monitor.Wait(_lock); // nothing to time out until the next frame
                    continue;
                }

                long now = Stopwatch.GetTimestamp();
                long deadline = s.LastFrameTimestamp + (long)(s.Timeout.TotalSeconds * Stopwatch.Frequency);
                if (now < deadline)
                {
                    Monitor.Wait(_lock, TimeSpan.FromSeconds((double)(deadline - now) / Stopwatch.Frequency));
                    continue;
                }

                stopped = s with
                {
                    Speed = 0,
                    StoppedByTimeout = true,
                    Timeouts = s.Timeouts + 1,
                    StopCause = s.Speed != 0 ? MotorStopCause.Timeout : s.StopCause,
                    StoppedTimestamp = s.Speed != 0 ? now : s.StoppedTimestamp,
                };
                _state = stopped;
                Monitor.PulseAll(_lock);
            }

            Reply(MotorProtocol.FormatStopped("timeout"));
            if (stopped.StopCause == MotorStopCause.Timeout && stopped.StoppedTimestamp != 0)
            {
                Raise(MotorStopped, new MotorStoppedEventArgs(stopped));
            }
        }
    }

    private void Reply(string line)
    {
        if (!_sendReplies || _disposed)
        {
            return;
        }

        byte[] bytes = Encoding.ASCII.GetBytes(line);
        lock (_writeLock)
        {
            try
            {
                _stream.Write(bytes, 0, bytes.Length);
                _stream.Flush();
            }
            catch (Exception ex) when (ex is IOException or TimeoutException or ObjectDisposedException or InvalidOperationException or NotSupportedException)
            {
                Interlocked.Increment(ref _repliesDropped);
            }
        }
    }

    private void Raise<T>(EventHandler<T>? handler, T args)
    {
        if (handler is null)
        {
            return;
        }

        try
        {
            handler(this, args);
        }
#pragma warning disable CA1031 // A test device keeps running whatever its handlers throw (documented).
        catch (Exception)
#pragma warning restore CA1031
        {
        }
    }
}
