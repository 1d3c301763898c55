namespace Clumsy.Sim.Missions;

/// <summary>What the end record of <c>run.jsonl</c> says beyond the counts the log keeps itself.</summary>
/// <param name="MissionTime">How long the mission ran on its clock.</param>
/// <param name="ExitCode">The run's exit code.</param>
/// <param name="Result">The summary's verdict in words.</param>
/// <param name="Signal">The signal that interrupted the run (<c>SIGINT</c>, <c>SIGTERM</c>), or null if it was not interrupted.</param>
/// <param name="TimedOut">Whether the mission's time limit stopped it.</param>
/// <param name="StopReason">Why the queue was stopped, or null.</param>
/// <param name="TicksRecorded">Ticks recorded (in memory; the log adds how many it wrote and dropped).</param>
/// <param name="Vehicle">The vehicle's state after it was stopped, when the files began to be written.</param>
/// <param name="Zeroings">How many times the pilot zeroed the drives (every stop other than a normal end).</param>
/// <param name="Rows">Each row's outcome.</param>
/// <param name="Problems">Output files that could not be written.</param>
internal sealed record RunLogEnd(
    TimeSpan MissionTime,
    int ExitCode,
    string Result,
    string? Signal,
    bool TimedOut,
    string? StopReason,
    long TicksRecorded,
    SimulatedVehicleState Vehicle,
    long Zeroings,
    IReadOnlyList<RowResult> Rows,
    IReadOnlyList<string> Problems);
