using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>A planned path as a polyline.</summary>
/// <param name="Label">What it is (<c>row 1.0</c>, <c>edge e3</c>).</param>
/// <param name="Points">Its points, mm, in order.</param>
/// <param name="Dashed">Drawn dashed: a VDA 5050 order's horizon (not yet released).</param>
public sealed record DashboardPath(string Label, IReadOnlyList<(double X, double Y)> Points, bool Dashed = false)
{
    /// <summary>Samples <paramref name="path"/> about every <paramref name="spacing"/> mm (lines by their ends).</summary>
    /// <param name="label">The label.</param>
    /// <param name="path">The path.</param>
    /// <param name="spacing">Sample distance along curves, mm; &gt; 0.</param>
    /// <returns>The polyline.</returns>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="spacing"/> is not positive.</exception>
    public static DashboardPath FromPath(string label, AgvPath path, double spacing = 50)
    {
        ArgumentNullException.ThrowIfNull(label);
        ArgumentNullException.ThrowIfNull(path);
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(spacing);
        var points = new List<(double X, double Y)>();
        foreach (PathSegment s in path.Segments)
        {
            (double x0, double y0) = s.Start;
            (double x1, double y1) = s.End;
            double chord = Math.Sqrt(((x1 - x0) * (x1 - x0)) + ((y1 - y0) * (y1 - y0)));
            bool straight = Math.Abs(chord - s.Length) < 1e-6 * Math.Max(1, s.Length);
            int n = straight ? 1 : Math.Clamp((int)Math.Ceiling(s.Length / spacing), 1, 2000);
            for (int i = points.Count == 0 ? 0 : 1; i <= n; i++)
            {
                points.Add(s.PointAt(s.Length * i / n));
            }
        }

        return new DashboardPath(label, points);
    }
}
