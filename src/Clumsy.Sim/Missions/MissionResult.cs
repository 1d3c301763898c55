using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>The outcome of a mission run.</summary>
/// <param name="ExitCode">0 when every row is Done; 1 when a row failed or was skipped (or the time limit stopped it, or an output file could not be written); 128 + the signal's number when it was interrupted: 130 for Ctrl-C (SIGINT), 143 for SIGTERM (see <see cref="MissionRunOptions.CancellationSignal"/>).</param>
/// <param name="MissionName">The mission's name.</param>
/// <param name="Rows">Each row's outcome, in order.</param>
/// <param name="Ticks">The tick statistics over every DriveTask of the mission.</param>
/// <param name="Tasks">Each DriveTask's statistics, in the order they ran.</param>
/// <param name="MissionTime">How long the mission ran on its clock.</param>
/// <param name="EndPose">The vehicle's true pose at the end.</param>
/// <param name="Interrupted">Whether it was cancelled (Ctrl-C, SIGTERM) or stopped by its time limit.</param>
/// <param name="OutputFiles">The files written.</param>
public sealed record MissionResult(
    int ExitCode,
    string MissionName,
    IReadOnlyList<RowResult> Rows,
    TickSummary Ticks,
    IReadOnlyList<TaskTicks> Tasks,
    TimeSpan MissionTime,
    Pose EndPose,
    bool Interrupted,
    IReadOnlyList<string> OutputFiles)
{
    /// <summary>Whether every row is Done.</summary>
    public bool Succeeded => ExitCode == 0;
}
