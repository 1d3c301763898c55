namespace Clumsy.Dashboard;

/// <summary>Tick statistics across a vehicle's DriveTasks.</summary>
/// <param name="Count">Ticks.</param>
/// <param name="Overruns">Overrunning ticks.</param>
/// <param name="P50Ns">Median lateness (bucket upper bound), ns.</param>
/// <param name="P99Ns">99th percentile, ns.</param>
/// <param name="MaxNs">Worst, ns.</param>
/// <param name="WindowMaxNs">The worst lateness of the ticks since the statistics were last read, ns; null if no tick ran.</param>
/// <param name="Fresh">Whether the statistics were read in this update (false: carried over; the page's lateness chart takes only fresh windows).</param>
internal readonly record struct TickView(long Count, long Overruns, long P50Ns, long P99Ns, long MaxNs, long? WindowMaxNs, bool Fresh = true);
