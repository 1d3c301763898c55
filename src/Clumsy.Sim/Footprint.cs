namespace Clumsy.Sim;

/// <summary>
/// The geometry of footprints: rectangles in a vehicle's body frame (a along the heading from the rear
/// axle, s to the left), and the distances the sensor and the collision check need. Allocation-free.
/// </summary>
internal static class Footprint
{
    /// <summary>The four corners of a body at a pose, world coordinates (counter-clockwise).</summary>
    public static void Corners(double x, double y, double heading, SimulatedVehicleOptions o, Span<double> cx, Span<double> cy)
    {
        double cos = Math.Cos(heading);
        double sin = Math.Sin(heading);
        double front = o.Wheelbase + o.FrontOverhang;
        double rear = -o.RearOverhang;
        double half = o.Width / 2;
        ReadOnlySpan<double> a = [rear, front, front, rear];
        ReadOnlySpan<double> s = [-half, -half, half, half];
        for (int i = 0; i < 4; i++)
        {
            cx[i] = x + (a[i] * cos) - (s[i] * sin);
            cy[i] = y + (a[i] * sin) + (s[i] * cos);
        }
    }

    /// <summary>
    /// The distance from a sensor at <paramref name="origin"/> along the body's axis to the nearest
    /// point of the polygon (world corners) inside the corridor |s| ≤ <paramref name="half"/> at or
    /// beyond the sensor; infinity when no part of it is there. The body frame is given by the pose.
    /// </summary>
    public static double AheadInCorridor(double x, double y, double cos, double sin, double origin, double half, bool backward, ReadOnlySpan<double> wx, ReadOnlySpan<double> wy)
    {
        // The polygon in the sensor's frame (a ahead of the sensor, s to the side), clipped to the
        // corridor and to the half-plane ahead; the nearest point is a vertex of what is left.
        Span<double> pa = stackalloc double[16];
        Span<double> ps = stackalloc double[16];
        Span<double> qa = stackalloc double[16];
        Span<double> qs = stackalloc double[16];
        int n = wx.Length;
        for (int i = 0; i < n; i++)
        {
            double dx = wx[i] - x;
            double dy = wy[i] - y;
            double a = (dx * cos) + (dy * sin);
            pa[i] = (backward ? -a : a) - origin;
            ps[i] = (-dx * sin) + (dy * cos);
        }

        n = Clip(pa, ps, n, qa, qs, 0, 1, 0);        // a ≥ 0
        n = Clip(qa, qs, n, pa, ps, 1, 0, -half);    // s ≥ −half
        n = Clip(pa, ps, n, qa, qs, -1, 0, -half);   // s ≤ half
        if (n == 0)
        {
            return double.PositiveInfinity;
        }

        double best = double.PositiveInfinity;
        for (int i = 0; i < n; i++)
        {
            best = Math.Min(best, qa[i]);
        }

        return Math.Max(0, best);
    }

    /// <summary>The clearance between two convex polygons: their distance, or 0 when they touch or overlap.</summary>
    public static double Clearance(ReadOnlySpan<double> ax, ReadOnlySpan<double> ay, ReadOnlySpan<double> bx, ReadOnlySpan<double> by)
    {
        if (Overlap(ax, ay, bx, by))
        {
            return 0;
        }

        return Math.Min(VertexToEdges(ax, ay, bx, by), VertexToEdges(bx, by, ax, ay));
    }

    /// <summary>Sutherland–Hodgman against the half-plane k_s·s + k_a·a ≥ c (here written as (ks, ka) = (coefficient of s, of a)).</summary>
    private static int Clip(ReadOnlySpan<double> ia, ReadOnlySpan<double> @is, int n, Span<double> oa, Span<double> os, double ks, double ka, double c)
    {
        int m = 0;
        for (int i = 0; i < n; i++)
        {
            int j = (i + 1) % n;
            double di = (ks * @is[i]) + (ka * ia[i]) - c;
            double dj = (ks * @is[j]) + (ka * ia[j]) - c;
            if (di >= 0)
            {
                oa[m] = ia[i];
                os[m] = @is[i];
                m++;
            }

            if ((di >= 0) != (dj >= 0))
            {
                double t = di / (di - dj);
                oa[m] = ia[i] + (t * (ia[j] - ia[i]));
                os[m] = @is[i] + (t * (@is[j] - @is[i]));
                m++;
            }
        }

        return m;
    }

    /// <summary>Separating-axis test of two convex polygons.</summary>
    private static bool Overlap(ReadOnlySpan<double> ax, ReadOnlySpan<double> ay, ReadOnlySpan<double> bx, ReadOnlySpan<double> by) =>
        !Separates(ax, ay, ax, ay, bx, by) && !Separates(bx, by, ax, ay, bx, by);

    private static bool Separates(ReadOnlySpan<double> ex, ReadOnlySpan<double> ey, ReadOnlySpan<double> ax, ReadOnlySpan<double> ay, ReadOnlySpan<double> bx, ReadOnlySpan<double> by)
    {
        for (int i = 0; i < ex.Length; i++)
        {
            int j = (i + 1) % ex.Length;
            double nx = -(ey[j] - ey[i]);
            double ny = ex[j] - ex[i];
            (double minA, double maxA) = Project(ax, ay, nx, ny);
            (double minB, double maxB) = Project(bx, by, nx, ny);
            if (maxA < minB || maxB < minA)
            {
                return true;
            }
        }

        return false;
    }

    private static (double Min, double Max) Project(ReadOnlySpan<double> x, ReadOnlySpan<double> y, double nx, double ny)
    {
        double min = double.PositiveInfinity;
        double max = double.NegativeInfinity;
        for (int i = 0; i < x.Length; i++)
        {
            double p = (x[i] * nx) + (y[i] * ny);
            min = Math.Min(min, p);
            max = Math.Max(max, p);
        }

        return (min, max);
    }

    /// <summary>The least distance from a vertex of polygon a to an edge of polygon b.</summary>
    private static double VertexToEdges(ReadOnlySpan<double> ax, ReadOnlySpan<double> ay, ReadOnlySpan<double> bx, ReadOnlySpan<double> by)
    {
        double best = double.PositiveInfinity;
        for (int i = 0; i < ax.Length; i++)
        {
            for (int j = 0; j < bx.Length; j++)
            {
                int k = (j + 1) % bx.Length;
                double ex = bx[k] - bx[j];
                double ey = by[k] - by[j];
                double len2 = (ex * ex) + (ey * ey);
                double t = len2 > 0 ? Math.Clamp((((ax[i] - bx[j]) * ex) + ((ay[i] - by[j]) * ey)) / len2, 0, 1) : 0;
                double dx = ax[i] - (bx[j] + (t * ex));
                double dy = ay[i] - (by[j] + (t * ey));
                best = Math.Min(best, Math.Sqrt((dx * dx) + (dy * dy)));
            }
        }

        return best;
    }
}
