using System.Diagnostics;
using System.Globalization;
using System.Text;

namespace Clumsy.Serial.Tests;

internal static class TestSupport
{
    /// <summary>The generous bound of every timing assert: a sanity bound on a noisy shared VM, not a performance target.</summary>
    public static readonly TimeSpan Sanity = TimeSpan.FromSeconds(1);

    /// <summary>How long a test waits for something that should happen at once.</summary>
    public static readonly TimeSpan Patience = TimeSpan.FromSeconds(5);

    /// <summary>A line with its checksum, as a host would send it.</summary>
    public static string Frame(string body) => $"{body}*{MotorProtocol.Checksum(body):X2}\n";

    public static void SendRaw(Stream s, string text)
    {
        s.Write(Encoding.ASCII.GetBytes(text));
        s.Flush();
    }

    public static double Ms(long fromTimestamp, long toTimestamp) => Stopwatch.GetElapsedTime(fromTimestamp, toTimestamp).TotalMilliseconds;

    /// <summary>The nearest-rank percentile.</summary>
    public static double Percentile(IReadOnlyList<double> values, double p)
    {
        var sorted = values.Order().ToArray();
        int rank = (int)Math.Ceiling(p / 100 * sorted.Length);
        return sorted[Math.Clamp(rank - 1, 0, sorted.Length - 1)];
    }

    public static string Summary(IReadOnlyList<double> ms) => string.Create(
        CultureInfo.InvariantCulture,
        $"n={ms.Count} min={ms.Min():0.000} p50={Percentile(ms, 50):0.000} p99={Percentile(ms, 99):0.000} max={ms.Max():0.000} ms");
}
