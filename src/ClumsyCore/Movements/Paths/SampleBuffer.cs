namespace ClumsyCore;

/// <summary>Grows the sample arrays of a path while its segments are sampled (construction only).</summary>
internal sealed class SampleBuffer
{
    public List<double> X { get; } = [];

    public List<double> Y { get; } = [];

    public List<double> Heading { get; } = [];

    public List<double> Curvature { get; } = [];

    public int Count => X.Count;

    public void Add(double x, double y, double heading, double curvature)
    {
        X.Add(x);
        Y.Add(y);
        Heading.Add(heading);
        Curvature.Add(curvature);
    }

    public void RemoveLast()
    {
        int i = X.Count - 1;
        X.RemoveAt(i);
        Y.RemoveAt(i);
        Heading.RemoveAt(i);
        Curvature.RemoveAt(i);
    }
}
