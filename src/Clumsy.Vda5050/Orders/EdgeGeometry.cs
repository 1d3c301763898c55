namespace Clumsy.Vda5050;

/// <summary>The straight line between two node positions, m and rad.</summary>
/// <param name="Length">m.</param>
/// <param name="Direction">rad, from the start node towards the end node.</param>
internal readonly record struct EdgeGeometry(double Length, double Direction)
{
    public static EdgeGeometry Of(NodePosition from, NodePosition to)
    {
        double dx = to.X - from.X;
        double dy = to.Y - from.Y;
        return new EdgeGeometry(Math.Sqrt((dx * dx) + (dy * dy)), Math.Atan2(dy, dx));
    }
}
