using System.Globalization;
using ScottPlot;

namespace Clumsy.Bench;

/// <summary>The PNG plots (ScottPlot), with log-scaled lateness axes so 5 µs and 20 ms fit on one plot.</summary>
internal static class Plots
{
    /// <summary>Lateness at or below this (including early ticks) is drawn in the first bin.</summary>
    private const double FloorUs = 0.1;

    /// <summary>Histogram bins per decade.</summary>
    private const int BinsPerDecade = 20;

    private static readonly Color[] s_palette =
    [
        Color.FromHex("#d62728"), Color.FromHex("#ff7f0e"), Color.FromHex("#9467bd"), Color.FromHex("#1f77b4"), Color.FromHex("#2ca02c"),
        Color.FromHex("#8c564b"), Color.FromHex("#e377c2"),
    ];

    /// <summary>One contender's lateness histogram: log x (µs), log y (ticks), p50/p99/p99.9 marked.</summary>
    /// <param name="path">The PNG to write.</param>
    /// <param name="title">The first title line.</param>
    /// <param name="d">The lateness against t0 + k·P (the bars).</param>
    /// <param name="skipAware">The lateness against each tick's own slot (drawn as dots), or null.</param>
    public static void LatenessHistogram(string path, string title, Distribution d, Distribution? skipAware = null)
    {
        var plt = new Plot();
        (double lo, double hi) = Range(Math.Min(d.Min, skipAware?.Min ?? d.Min), Math.Max(d.Max, skipAware?.Max ?? d.Max));
        int bins = (int)Math.Round((hi - lo) * BinsPerDecade);
        long[] Bin(Distribution dist)
        {
            long[] c = new long[bins];
            foreach (long ns in dist.Sorted)
            {
                double x = Math.Log10(Math.Max(FloorUs, ns / 1e3));
                c[Math.Clamp((int)((x - lo) * BinsPerDecade), 0, bins - 1)]++;
            }

            return c;
        }

        long[] counts = Bin(d);

        const double yBase = -0.35;
        var bars = new List<Bar>();
        double width = 1.0 / BinsPerDecade;
        for (int i = 0; i < bins; i++)
        {
            if (counts[i] == 0)
            {
                continue;
            }

            bars.Add(new Bar
            {
                Position = lo + ((i + 0.5) * width),
                Value = Math.Log10(counts[i]),
                ValueBase = yBase,
                Size = width * 0.92,
                FillColor = s_palette[3],
                LineWidth = 0,
            });
        }

        var barPlot = plt.Add.Bars(bars);
        barPlot.LegendText = "ticks, lateness vs t0 + k·P";
        double yMax = bars.Count == 0 ? 1 : bars.Max(b => b.Value);
        if (skipAware is not null && skipAware.Count > 0)
        {
            long[] alt = Bin(skipAware);
            var xs = new List<double>();
            var ys = new List<double>();
            for (int i = 0; i < bins; i++)
            {
                if (alt[i] > 0)
                {
                    xs.Add(lo + ((i + 0.5) * width));
                    ys.Add(Math.Log10(alt[i]));
                }
            }

            var dots = plt.Add.ScatterPoints(xs.ToArray(), ys.ToArray());
            dots.Color = Colors.Black;
            dots.MarkerSize = 6;
            dots.MarkerShape = MarkerShape.OpenCircle;
            dots.LegendText = $"same ticks vs their own slot (skip-aware), p99 = {Fmt.Us(skipAware.Percentile(0.99))} µs";
            yMax = Math.Max(yMax, ys.Count == 0 ? 0 : ys.Max());
        }

        (string Name, double Q, Color Color)[] marks =
        [
            ("p50", 0.50, s_palette[4]),
            ("p99", 0.99, s_palette[1]),
            ("p99.9", 0.999, s_palette[0]),
        ];
        foreach ((string name, double q, Color color) in marks)
        {
            double us = d.Percentile(q) / 1e3;
            var line = plt.Add.VerticalLine(Math.Log10(Math.Max(FloorUs, us)));
            line.Color = color;
            line.LineWidth = 2;
            line.LinePattern = name == "p99.9" ? LinePattern.Dotted : LinePattern.Dashed;
            line.LegendText = $"{name} = {Fmt.Us(d.Percentile(q))} µs";
        }

        plt.ShowLegend(Edge.Bottom);
        int early = d.Sorted.ToArray().Count(v => v <= FloorUs * 1e3);
        string earlyNote = early > 0 ? $", {Fmt.N(early)} at ≤ {FloorUs} µs (early) in the first bin" : string.Empty;
        plt.Title($"{title}\n{Fmt.N(d.Count)} ticks, min {Fmt.Us(d.Min)} µs, max {Fmt.Us(d.Max)} µs{earlyNote}", size: 14);
        plt.XLabel("tick lateness (µs, log scale)");
        plt.YLabel("ticks (log scale)");
        plt.Axes.Bottom.TickGenerator = LogTicks(FormatUs);
        plt.Axes.Left.TickGenerator = LogTicks(FormatCount);
        plt.Axes.SetLimits(lo, hi, yBase, Math.Max(1, yMax) + 0.4);
        Directory.CreateDirectory(Path.GetDirectoryName(path)!);
        plt.SavePng(path, 1000, 640);
    }

    /// <summary>Every contender of a scenario on one plot: the fraction of ticks later than x (log-log), which shows the tails.</summary>
    public static void LatenessOverlay(string path, string title, IReadOnlyList<(string Name, Distribution Dist)> series)
    {
        var plt = new Plot();
        long min = series.Where(s => s.Dist.Count > 0).Select(s => s.Dist.Min).DefaultIfEmpty(0).Min();
        long max = series.Where(s => s.Dist.Count > 0).Select(s => s.Dist.Max).DefaultIfEmpty(1000).Max();
        (double lo, double hi) = Range(min, max);
        double yMin = 0;
        for (int si = 0; si < series.Count; si++)
        {
            (string name, Distribution d) = series[si];
            if (d.Count == 0)
            {
                continue;
            }

            var xs = new List<double>();
            var ys = new List<double>();
            ReadOnlySpan<long> sorted = d.Sorted;
            int n = sorted.Length;

            // Sample the survival function on a log grid: y = fraction of ticks with lateness >= x.
            int idx = 0;
            for (int g = 0; g <= (hi - lo) * 50; g++)
            {
                double x = lo + (g / 50.0);
                double ns = Math.Pow(10, x) * 1e3;
                while (idx < n && Math.Max(FloorUs * 1e3, sorted[idx]) < ns)
                {
                    idx++;
                }

                if (idx >= n)
                {
                    break;
                }

                xs.Add(x);
                ys.Add(Math.Log10((n - idx) / (double)n));
            }

            if (xs.Count == 0)
            {
                continue;
            }

            yMin = Math.Min(yMin, ys.Min());
            var sc = plt.Add.ScatterLine(xs.ToArray(), ys.ToArray());
            sc.Color = s_palette[si % s_palette.Length];
            sc.LineWidth = 2;
            sc.LegendText = name;
        }

        var p99 = plt.Add.HorizontalLine(-2);
        p99.Color = Colors.Gray;
        p99.LinePattern = LinePattern.Dotted;
        p99.LegendText = "1 % of ticks (p99)";
        plt.ShowLegend(Alignment.LowerLeft);
        plt.Title(title, size: 14);
        plt.XLabel("tick lateness against t0 + k·P (µs, log scale)");
        plt.YLabel("fraction of ticks at least this late (log scale)");
        plt.Axes.Bottom.TickGenerator = LogTicks(FormatUs);
        plt.Axes.Left.TickGenerator = LogTicks(FormatFraction);
        plt.Axes.SetLimits(lo, hi, Math.Floor(yMin) - 0.1, 0.1);
        Directory.CreateDirectory(Path.GetDirectoryName(path)!);
        plt.SavePng(path, 1000, 560);
    }

    /// <summary>The log10(µs) range to draw: whole decades around the data, at least two.</summary>
    private static (double Lo, double Hi) Range(long minNs, long maxNs)
    {
        double lo = Math.Floor(Math.Log10(Math.Max(FloorUs, minNs / 1e3)));
        double hi = Math.Ceiling(Math.Log10(Math.Max(FloorUs * 10, maxNs / 1e3)) + 1e-9);
        if (hi - lo < 2)
        {
            hi = lo + 2;
        }

        return (lo, hi);
    }

    private static ScottPlot.TickGenerators.NumericAutomatic LogTicks(Func<double, string> format) => new()
    {
        LabelFormatter = format,
        IntegerTicksOnly = true,
        MinorTickGenerator = new ScottPlot.TickGenerators.LogMinorTickGenerator(),
    };

    private static string FormatUs(double log10Us)
    {
        double us = Math.Pow(10, log10Us);
        return us >= 1e6 ? (us / 1e6).ToString("0.###", CultureInfo.InvariantCulture) + " s"
            : us >= 1e3 ? (us / 1e3).ToString("0.###", CultureInfo.InvariantCulture) + " ms"
            : us.ToString("0.###", CultureInfo.InvariantCulture) + " µs";
    }

    private static string FormatCount(double log10) => log10 < -0.01 ? string.Empty : Math.Pow(10, log10).ToString("N0", CultureInfo.InvariantCulture);

    private static string FormatFraction(double log10) => log10 > 0.01 ? string.Empty : Math.Pow(10, log10).ToString("0.######", CultureInfo.InvariantCulture);
}
