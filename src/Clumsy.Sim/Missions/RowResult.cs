using ClumsyCore;

namespace Clumsy.Sim.Missions;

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
