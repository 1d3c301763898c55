using System.Diagnostics;

namespace Clumsy.Serial;

/// <summary>Why a <see cref="SimulatedMotorController"/>'s motor stopped.</summary>
public enum MotorStopCause
{
    /// <summary>It has not stopped since it last ran, or it never ran.</summary>
    None,

    /// <summary>A set-point with speed 0.</summary>
    SetPoint,

    /// <summary>A zero frame (<c>Z</c>).</summary>
    Zero,

    /// <summary>No valid frame arrived within the controller's timeout.</summary>
    Timeout,
}

/// <summary>A snapshot of a <see cref="SimulatedMotorController"/>: the motor and the link, read together.</summary>
/// <param name="Speed">Drive-wheel speed now, mm/s.</param>
/// <param name="AngleMrad">Steering angle set-point now, milliradians (held, not zeroed, by a timeout).</param>
/// <param name="Timeout">The controller's timeout now.</param>
/// <param name="LastFrameTimestamp">When the last valid frame was read (<see cref="Stopwatch.GetTimestamp"/>), or 0 for none.</param>
/// <param name="LastSequence">The sequence number of the last valid frame, or -1.</param>
/// <param name="StoppedByTimeout">Whether the timeout stopped the motor; it stays true, and the motor stopped, until a set-point arrives.</param>
/// <param name="StopCause">Why the motor last stopped (<see cref="MotorStopCause.None"/> while it runs).</param>
/// <param name="StoppedTimestamp">When the motor last stopped (<see cref="Stopwatch.GetTimestamp"/>), or 0.</param>
/// <param name="Frames">Valid frames read.</param>
/// <param name="Errors">Lines refused: malformed, bad checksum, out of range, too long.</param>
/// <param name="LastError">The reason of the last refusal (a <c>MotorProtocol.Error…</c> constant), or null.</param>
/// <param name="Timeouts">How many times the timeout fired.</param>
/// <param name="LinkClosed">Whether the link has closed (end of stream or an I/O error); the timeout still runs.</param>
public readonly record struct SimulatedMotorState(
    int Speed,
    int AngleMrad,
    TimeSpan Timeout,
    long LastFrameTimestamp,
    int LastSequence,
    bool StoppedByTimeout,
    MotorStopCause StopCause,
    long StoppedTimestamp,
    long Frames,
    long Errors,
    string? LastError,
    long Timeouts,
    bool LinkClosed)
{
    /// <summary>How long after the last valid frame the motor stopped (meaningful when <see cref="StoppedByTimeout"/>).</summary>
    public TimeSpan SilenceBeforeStop => LastFrameTimestamp == 0 || StoppedTimestamp == 0 ? TimeSpan.Zero : Stopwatch.GetElapsedTime(LastFrameTimestamp, StoppedTimestamp);
}

/// <summary>A line the <see cref="SimulatedMotorController"/> read: a valid frame, or a refused line.</summary>
public sealed class MotorLineEventArgs : EventArgs
{
    /// <summary>Creates the event's data.</summary>
    /// <param name="timestamp">When it was read (<see cref="Stopwatch.GetTimestamp"/>).</param>
    /// <param name="line">The line as read, without its <c>\n</c>.</param>
    /// <param name="frame">The frame, when valid.</param>
    /// <param name="error">The reason it was refused, or null when valid.</param>
    public MotorLineEventArgs(long timestamp, string line, MotorFrame? frame, string? error)
    {
        Timestamp = timestamp;
        Line = line;
        Frame = frame;
        Error = error;
    }

    /// <summary>When it was read (<see cref="Stopwatch.GetTimestamp"/>).</summary>
    public long Timestamp { get; }

    /// <summary>The line as read, without its <c>\n</c> (empty for a line that was too long).</summary>
    public string Line { get; }

    /// <summary>The frame, when valid.</summary>
    public MotorFrame? Frame { get; }

    /// <summary>The reason it was refused (a <c>MotorProtocol.Error…</c> constant), or null when valid.</summary>
    public string? Error { get; }
}

/// <summary>The motor stopped.</summary>
public sealed class MotorStoppedEventArgs : EventArgs
{
    /// <summary>Creates the event's data.</summary>
    /// <param name="state">The controller's state just after the stop.</param>
    public MotorStoppedEventArgs(SimulatedMotorState state) => State = state;

    /// <summary>The controller's state just after the stop.</summary>
    public SimulatedMotorState State { get; }
}

/// <summary>Settings of a <see cref="SimulatedMotorController"/>.</summary>
/// <remarks>Read once, when the controller is created.</remarks>
public sealed class SimulatedMotorControllerOptions
{
    /// <summary>The timeout until a <c>T</c> frame sets another (default 100 ms; 10 ms – 60 s).</summary>
    public TimeSpan Timeout { get; init; } = TimeSpan.FromMilliseconds(MotorProtocol.DefaultTimeoutMs);

    /// <summary>Whether it answers every line (<c>A</c>, <c>E</c>) and reports its timeout stops (<c>X</c>); default true.</summary>
    public bool SendReplies { get; init; } = true;

    /// <summary>The longest a reply's write may take before the reply is dropped (default 50 ms).</summary>
    public TimeSpan ReplyWriteTimeout { get; init; } = TimeSpan.FromMilliseconds(50);
}
