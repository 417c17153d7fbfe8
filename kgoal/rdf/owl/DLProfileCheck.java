import java.io.File;
import java.io.PrintStream;
import java.util.ArrayList;
import java.util.List;

import org.semanticweb.owlapi.apibinding.OWLManager;
import org.semanticweb.owlapi.io.FileDocumentSource;
import org.semanticweb.owlapi.io.OWLOntologyLoaderMetaData;
import org.semanticweb.owlapi.io.RDFNode;
import org.semanticweb.owlapi.io.RDFParserMetaData;
import org.semanticweb.owlapi.io.RDFResource;
import org.semanticweb.owlapi.io.RDFTriple;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.MissingImportHandlingStrategy;
import org.semanticweb.owlapi.model.OWLAnnotationProperty;
import org.semanticweb.owlapi.model.OWLDataFactory;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyFormat;
import org.semanticweb.owlapi.model.OWLOntologyLoaderConfiguration;
import org.semanticweb.owlapi.model.OWLOntologyManager;
import org.semanticweb.owlapi.profiles.OWL2DLProfile;
import org.semanticweb.owlapi.profiles.OWLProfileReport;
import org.semanticweb.owlapi.profiles.OWLProfileViolation;

/**
 * Checks ontology files against the OWL 2 DL profile with the OWL API (3.4, as shipped with
 * owlready2).
 *
 * <p>Usage: {@code java DLProfileCheck FILE...}. For every file it prints one line
 * {@code FILE<TAB>N} followed by N lines, each {@code V<TAB>violation} (one OWL 2 DL profile
 * violation, or one RDF triple the parser could not turn into OWL, which is not DL either).
 * Newlines inside a message are replaced by spaces so one message is one line. Nothing else goes
 * to stdout (the real stdout is kept for the report; library chatter is sent to stderr). Exit
 * status 0 when every file was read, 2 when one could not be loaded (the reason on stderr).
 */
public final class DLProfileCheck {

    private DLProfileCheck() {
    }

    public static void main(String[] args) {
        PrintStream report = System.out;
        System.setOut(System.err);
        if (args.length == 0) {
            System.err.println("usage: java DLProfileCheck FILE...");
            System.exit(2);
        }
        int status = 0;
        for (String path : args) {
            try {
                List<String> violations = check(new File(path));
                report.println(path + "\t" + violations.size());
                for (String violation : violations) {
                    report.println("V\t" + violation);
                }
            } catch (Exception e) {
                System.err.println("cannot load " + path + ": " + oneLine(String.valueOf(e)));
                status = 2;
            }
        }
        report.flush();
        System.exit(status);
    }

    static List<String> check(File file) throws Exception {
        OWLOntologyManager manager = OWLManager.createOWLOntologyManager();
        OWLOntologyLoaderConfiguration config = new OWLOntologyLoaderConfiguration()
                .setMissingImportHandlingStrategy(MissingImportHandlingStrategy.SILENT);
        OWLOntology ontology =
                manager.loadOntologyFromOntologyDocument(new FileDocumentSource(file), config);
        List<String> out = new ArrayList<String>();
        OWLOntologyFormat format = manager.getOntologyFormat(ontology);
        if (format != null) {
            OWLOntologyLoaderMetaData meta = format.getOntologyLoaderMetaData();
            if (meta instanceof RDFParserMetaData) {
                for (RDFTriple triple : ((RDFParserMetaData) meta).getUnparsedTriples()) {
                    if (parsedAsAnnotation(ontology, manager.getOWLDataFactory(), triple)) {
                        continue;
                    }
                    out.add("Unparsed triple (not OWL 2 DL): " + oneLine(triple.toString()));
                }
            }
        }
        OWLProfileReport profileReport = new OWL2DLProfile().checkOntology(ontology);
        for (OWLProfileViolation violation : profileReport.getViolations()) {
            out.add(oneLine(violation.toString()));
        }
        return out;
    }

    /**
     * OWL API 3.4 lists IRI-valued annotation triples among the unparsed triples even though it
     * did turn them into annotations; such a triple is not a violation.
     */
    private static boolean parsedAsAnnotation(
            OWLOntology ontology, OWLDataFactory factory, RDFTriple triple) {
        RDFResource subject = triple.getSubject();
        RDFResource predicate = triple.getPredicate();
        RDFNode object = triple.getObject();
        if (subject.isAnonymous() || object.isLiteral() || ((RDFResource) object).isAnonymous()) {
            return false;
        }
        IRI value = ((RDFResource) object).getResource();
        OWLAnnotationProperty property =
                factory.getOWLAnnotationProperty(predicate.getResource());
        if (ontology.containsAxiom(factory.getOWLAnnotationAssertionAxiom(
                property, subject.getResource(), value))) {
            return true;
        }
        IRI ontologyIri = ontology.getOntologyID().getOntologyIRI();
        return subject.getResource().equals(ontologyIri)
                && ontology.getAnnotations().contains(factory.getOWLAnnotation(property, value));
    }

    private static String oneLine(String text) {
        return text.replaceAll("\\s*[\\r\\n]+\\s*", " ").trim();
    }
}
