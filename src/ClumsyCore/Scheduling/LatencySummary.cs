namespace ClumsyCore;

/// <summary>A summary of a distribution of durations, in nanoseconds.</summary>
/// <param name="Count">Number of samples.</param>
/// <param name="MinNs">Smallest sample.</param>
/// <param name="MeanNs">Mean.</param>
/// <param name="P50Ns">Median (histogram estimate, within about 3 %).</param>
/// <param name="P99Ns">99th percentile (histogram estimate).</param>
/// <param name="P999Ns">99.9th percentile (histogram estimate).</param>
/// <param name="MaxNs">Largest sample.</param>
public readonly record struct LatencySummary(long Count, long MinNs, double MeanNs, long P50Ns, long P99Ns, long P999Ns, long MaxNs)
{
    /// <summary>Formats the summary in microseconds.</summary>
    /// <returns>A one-line summary.</returns>
    public override string ToString() => Count == 0
        ? "no samples"
        : $"min {MinNs / 1e3:F1} µs, mean {MeanNs / 1e3:F1} µs, p50 {P50Ns / 1e3:F1} µs, p99 {P99Ns / 1e3:F1} µs, p99.9 {P999Ns / 1e3:F1} µs, max {MaxNs / 1e3:F1} µs (n={Count})";
}
