using System.Diagnostics;

namespace Clumsy.Serial;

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
