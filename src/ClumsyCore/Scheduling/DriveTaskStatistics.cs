namespace ClumsyCore;

/// <summary>A snapshot of a DriveTask's tick statistics.</summary>
/// <param name="Ticks">Completed or attempted <c>MoveNext()</c> calls of the movement.</param>
/// <param name="Overruns">Ticks whose <c>MoveNext()</c> ended after the next tick's deadline.</param>
/// <param name="MissedSlots">Deadlines skipped because of overruns (no catch-up ticks are run).</param>
/// <param name="Lateness">Tick start minus its deadline <c>t0 + k·P</c>, for every tick but the first.</param>
/// <param name="MoveNextDuration">How long the movement's <c>MoveNext()</c> took.</param>
/// <param name="StartLatency">The first tick's lateness: from <c>WaitDriveTaskBegin</c> to the first <c>MoveNext()</c> (thread start included).</param>
/// <param name="Interval">The tick period P this task runs with.</param>
/// <param name="Priority">What the loop thread obtained from the operating system.</param>
/// <param name="ConditionPolls">Rounds in which the <c>DoUntil</c> conditions were polled.</param>
public readonly record struct DriveTaskStatistics(
    long Ticks,
    long Overruns,
    long MissedSlots,
    LatencySummary Lateness,
    LatencySummary MoveNextDuration,
    TimeSpan StartLatency,
    TimeSpan Interval,
    GrantedPriority Priority,
    long ConditionPolls)
{
    /// <summary>Formats the statistics on one line.</summary>
    /// <returns>A summary.</returns>
    public override string ToString() =>
        $"{Ticks} ticks at {Interval.TotalMilliseconds:0.###} ms, {Overruns} overruns ({MissedSlots} slots missed), lateness: {Lateness}; MoveNext: {MoveNextDuration}; priority {Priority}";
}
