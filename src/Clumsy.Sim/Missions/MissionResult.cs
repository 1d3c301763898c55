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

/// <summary>One row's outcome, from <c>queueInfo[i]</c>.</summary>
/// <param name="Index">The row's index.</param>
/// <param name="Name">The row's name.</param>
/// <param name="State">Done, Failed or Skipped.</param>
/// <param name="Duration">How long it ran.</param>
/// <param name="StoppedReason">The <c>stopped_reason</c> of its last DriveTask, or null if it ran none.</param>
/// <param name="Exception">The exception that failed it, or null.</param>
/// <param name="ActionStates">Each action's state.</param>
/// <param name="Notes">What happened beyond the states: obstacle stops, conditions that fired.</param>
public sealed record RowResult(
    int Index,
    string Name,
    QueueItemState State,
    TimeSpan Duration,
    int? StoppedReason,
    Exception? Exception,
    IReadOnlyList<QueueItemState> ActionStates,
    IReadOnlyList<string> Notes);

/// <summary>Tick statistics merged over several DriveTasks.</summary>
/// <param name="Tasks">How many DriveTasks.</param>
/// <param name="Ticks">Ticks in all.</param>
/// <param name="Overruns">Overrunning ticks in all.</param>
/// <param name="MissedSlots">Slots skipped after overruns, in all.</param>
/// <param name="LatenessP50Ns">Median lateness (from the merged histograms).</param>
/// <param name="LatenessP99Ns">99th percentile lateness (from the merged histograms).</param>
/// <param name="LatenessMaxNs">Largest lateness.</param>
/// <param name="MoveNextMaxNs">Longest <c>MoveNext()</c>.</param>
/// <param name="Histogram">The merged lateness histogram's non-empty buckets (lower ns, upper ns, count).</param>
public sealed record TickSummary(
    int Tasks,
    long Ticks,
    long Overruns,
    long MissedSlots,
    long LatenessP50Ns,
    long LatenessP99Ns,
    long LatenessMaxNs,
    long MoveNextMaxNs,
    IReadOnlyList<(long LowerNs, long UpperNs, long Count)> Histogram);

/// <summary>One DriveTask's statistics.</summary>
/// <param name="Name">The task's name (<c>row.action.phase</c>).</param>
/// <param name="Statistics">Its statistics.</param>
public sealed record TaskTicks(string Name, DriveTaskStatistics Statistics);
