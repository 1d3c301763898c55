using System.Diagnostics;

namespace Clumsy.Serial;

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
