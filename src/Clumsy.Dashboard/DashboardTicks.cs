namespace Clumsy.Dashboard;

/// <summary>Tick statistics of a vehicle's DriveTasks so far.</summary>
/// <param name="Count">Ticks run.</param>
/// <param name="Overruns">Ticks that started a whole interval or more late.</param>
/// <param name="P50Ns">Median lateness, ns.</param>
/// <param name="P99Ns">99th percentile of the lateness, ns.</param>
/// <param name="MaxNs">The worst lateness, ns.</param>
/// <param name="WindowMaxNs">The worst lateness of the ticks since the previous frame, ns; null if none ran.</param>
public sealed record DashboardTicks(long Count, long Overruns, long P50Ns, long P99Ns, long MaxNs, long? WindowMaxNs);
