namespace Clumsy.Sim.Missions;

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
